(* Methods and inheritance, methods declared inside their FUNCTION_BLOCK (IEC 61131-3
   3rd ed.): re-typed in reduced form from RuSTy's lit tests (tests/lit/single/oop/). *)

(*@ case method_locals_shadow_the_block  from: rusty lit/single/oop/fb_method_shadowing.st *)
(*@ expect main.r = [42, 20, 63] *)
FUNCTION_BLOCK foo
VAR bar : DINT := 42; END_VAR
VAR_OUTPUT seen : DINT; END_VAR
    METHOD addToBar : DINT
    VAR_INPUT in : INT; END_VAR
    VAR bar : DINT := 17; END_VAR
        bar := in + bar;
        addToBar := bar;
    END_METHOD
    METHOD addToLocalBar : DINT
    VAR_INPUT in : INT; END_VAR
    VAR bar : DINT := 17; END_VAR
        THIS^.bar := in + bar;
        addToLocalBar := THIS^.bar;
    END_METHOD
addToBar(3);
seen := bar;
END_FUNCTION_BLOCK
PROGRAM main
VAR fb : foo; r : ARRAY[1..3] OF DINT; END_VAR
fb();
r[1] := fb.seen;
r[2] := fb.addToBar(3);
r[3] := fb.addToLocalBar(46);
END_PROGRAM

(*@ case super_and_own_method_with_default_inputs  from: rusty lit/single/oop/super_keyword_overridden_method.st *)
(*@ expect main.inst.r = [20, 110, 0, 990] *)
FUNCTION_BLOCK fb
VAR x : INT := 10; END_VAR
METHOD foo : INT
VAR_INPUT a : INT := 100; END_VAR
foo := a + x;
END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK fb2 EXTENDS fb
VAR_OUTPUT r : ARRAY[1..4] OF INT; END_VAR
METHOD foo : INT
VAR_INPUT a : INT := 1000; END_VAR
foo := a - x;
END_METHOD
r[1] := SUPER^.foo(x);
r[2] := SUPER^.foo();
r[3] := foo(x);
r[4] := foo();
END_FUNCTION_BLOCK
PROGRAM main
VAR inst : fb2; END_VAR
inst();
END_PROGRAM

(*@ case method_output_formal_and_positional  from: rusty lit/single/oop/method_var_output.st *)
(*@ expect main.a = 'hello' *)
(*@ expect main.b = 'hello' *)
FUNCTION_BLOCK foo
METHOD baz
VAR_OUTPUT out : STRING; END_VAR
out := 'hello';
END_METHOD
END_FUNCTION_BLOCK
PROGRAM main
VAR a, b : STRING; fb : foo; END_VAR
fb.baz(out => a);
b := 'reset';
fb.baz(out => b);
END_PROGRAM

(*@ case inherited_method_and_own_body  from: rusty lit/single/oop/fb_with_super_class_method_calls.st *)
(*@ expect main.a = 'hello' *)
(*@ expect main.b = 'world' *)
FUNCTION_BLOCK foo
VAR_OUTPUT s : STRING; END_VAR
METHOD baz
s := 'hello';
END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK bar EXTENDS foo
s := 'world';
END_FUNCTION_BLOCK
PROGRAM main
VAR fb : bar; a, b : STRING; END_VAR
fb.baz();
a := fb.s;
fb();
b := fb.s;
END_PROGRAM
