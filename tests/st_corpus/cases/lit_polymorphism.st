(* Interfaces and overrides, methods declared inside their blocks: re-typed in reduced form
   from RuSTy's lit tests (tests/lit/single/polymorphism/). *)

(*@ case interface_dispatch  from: rusty lit/single/polymorphism/interfaces/basic.st *)
(*@ expect main.r = [1, 2, 3] *)
INTERFACE Identifier
    METHOD Id : INT
    END_METHOD
END_INTERFACE
FUNCTION_BLOCK FB1 IMPLEMENTS Identifier
    METHOD Id : INT
        Id := 1;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB2 IMPLEMENTS Identifier
    METHOD Id : INT
        Id := 2;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB3 IMPLEMENTS Identifier
    METHOD Id : INT
        Id := 3;
    END_METHOD
END_FUNCTION_BLOCK
PROGRAM main
VAR f1 : FB1; f2 : FB2; f3 : FB3; ref : Identifier; r : ARRAY[1..3] OF INT; END_VAR
ref := f1; r[1] := ref.Id();
ref := f2; r[2] := ref.Id();
ref := f3; r[3] := ref.Id();
END_PROGRAM

(*@ case property_get_set_keywords  from: rusty lit/single/polymorphism/interfaces/properties/basic_get_set.st *)
(*@ na PROPERTY_GET / PROPERTY_SET as declarations is RuSTy's spelling; TwinCAT's is a PROPERTY with Get and Set accessors (test_st_properties.py, test_st_interfaces.py) *)

(*@ case overrides_along_an_inheritance_chain  from: rusty lit/single/polymorphism/inheritance_chain.st (through interfaces, not pointers) *)
(*@ expect main.r = [1234, 1534, 1564, 1567] *)
INTERFACE I_A
    METHOD Code : INT
    END_METHOD
END_INTERFACE
FUNCTION_BLOCK A IMPLEMENTS I_A
    METHOD A1 : INT
        A1 := 1;
    END_METHOD
    METHOD A2 : INT
        A2 := 2;
    END_METHOD
    METHOD A3 : INT
        A3 := 3;
    END_METHOD
    METHOD A4 : INT
        A4 := 4;
    END_METHOD
    METHOD Code : INT
        Code := A1() * 1000 + A2() * 100 + A3() * 10 + A4();
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK B EXTENDS A
    METHOD A2 : INT
        A2 := 5;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK C EXTENDS B
    METHOD A3 : INT
        A3 := 6;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK DD EXTENDS C
    METHOD A4 : INT
        A4 := 7;
    END_METHOD
END_FUNCTION_BLOCK
PROGRAM main
VAR a : A; b : B; c : C; d : DD; refs : ARRAY[1..4] OF I_A; r : ARRAY[1..4] OF INT; k : INT; END_VAR
refs[1] := a; refs[2] := b; refs[3] := c; refs[4] := d;
FOR k := 1 TO 4 DO r[k] := refs[k].Code(); END_FOR
END_PROGRAM
