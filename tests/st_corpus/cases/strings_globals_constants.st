(* Strings, globals and constants: re-typed in reduced form from RuSTy's
   tests/correctness/strings.rs, global_variables.rs and constants.rs. *)

(*@ case literals_fit_or_are_truncated  from: rusty strings.rs string_assignment_from_smaller_literal, ..._bigger_literal *)
(*@ expect main.x = 'hello' *)
(*@ expect main.y = 'hello' *)
(*@ expect main.u = 'hell' *)
(*@ expect main.v = 'hell' *)
PROGRAM main
VAR x : STRING[6]; y : WSTRING[6]; u : STRING[4]; v : WSTRING[4]; END_VAR
x := 'hello'; y := "hello"; u := 'hello'; v := "hello";
END_PROGRAM

(*@ case strings_copied_into_shorter_and_longer  from: rusty strings.rs string_assignment_from_smaller_string, ..._bigger_string *)
(*@ expect main.x = 'hello' *)
(*@ expect main.s = 'hell' *)
(*@ expect main.u = 'hello' *)
(*@ expect main.w = 'hell' *)
(*@ expect main.t = '' *)
PROGRAM main
VAR x : STRING[6]; y : STRING[5]; s, t : STRING[4]; u : WSTRING[6]; v : WSTRING[5]; w : WSTRING[4]; END_VAR
y := 'hello'; x := y; s := y;
v := "hello"; u := v; w := v;
END_PROGRAM

(*@ case function_results_of_string_types  from: rusty strings.rs string_assignment_from_smaller_function, ..._bigger_function *)
(*@ expect main.x = 'hello' *)
(*@ expect main.y = 'hell' *)
(*@ expect main.z = 'hell' *)
TYPE ReturnString : STRING[5] := ''; END_TYPE
FUNCTION hello : ReturnString
hello := 'hello';
END_FUNCTION
FUNCTION hello10 : STRING[10]
hello10 := 'hello foo';
END_FUNCTION
PROGRAM main
VAR x : STRING[6]; y, z : STRING[4]; END_VAR
x := hello(); y := hello(); z := hello10();
END_PROGRAM

(*@ case string_inputs_truncate  from: rusty strings.rs string_parameter_assignment_in_functions_with_multiple_size2 *)
(*@ expect main.x = 'hello' *)
(*@ expect main.y = 'hello' *)
FUNCTION small : STRING[10]
VAR_INPUT p : STRING[5]; END_VAR
small := p;
END_FUNCTION
FUNCTION big : STRING[10]
VAR_INPUT p : STRING[15]; END_VAR
big := p;
END_FUNCTION
PROGRAM main
VAR x, y : STRING[20]; END_VAR
x := small('hello world');
y := big('hello');
END_PROGRAM

(*@ case string_array_initial_list  from: rusty strings.rs initialization_of_string_arrays *)
(*@ expect main.x = 'hello' *)
(*@ expect main.y = 'world' *)
(*@ expect main.z = 'ten chars!' *)
VAR_GLOBAL texts : ARRAY[0..2] OF STRING[10] := ['hello', 'world', 'ten chars!']; END_VAR
PROGRAM main
VAR x, y, z : STRING[10]; END_VAR
x := texts[0]; y := texts[1]; z := texts[2];
END_PROGRAM

(*@ case external_string_function  from: rusty strings.rs string_as_function_parameters *)
(*@ na an @EXTERNAL function with a {ref} input bound to C code: RuSTy's linkage; ours supplies platform functions in Python by pragma *)

(*@ case long_string_through_a_function  from: rusty strings.rs string_as_function_return_type_does_not_truncate *)
(*@ expect main.n = 100 *)
(*@ expect main.ok = TRUE *)
FUNCTION foo : STRING[100]
VAR_INPUT p : STRING[100]; END_VAR
foo := p;
END_FUNCTION
PROGRAM main
VAR x : STRING[100]; n : INT; ok : BOOL; END_VAR
x := foo('GgViP2TkkjibOk7pqC2IzmQ901HXiNmDzLYYLpDT5yPqMvcGNzYxvujpRcYGcACl65gjrUwWmfhIpiS9ucekhuSX0F5ktHBaVT8e');
n := LEN(x);
ok := RIGHT(x, 4) = 'VT8e';
END_PROGRAM

(*@ case string_through_an_in_out  from: rusty strings.rs string_ref_returned_from_wrapper_function_does_not_truncate *)
(*@ expect main.x = 'abcdefghij0123456789' *)
FUNCTION bar : DINT
VAR_INPUT src : STRING[100]; END_VAR
VAR_IN_OUT dst : STRING[100]; END_VAR
dst := src;
END_FUNCTION
FUNCTION foo : STRING[100]
VAR_INPUT p : STRING[100]; END_VAR
VAR t : STRING[100]; END_VAR
bar(p, t);
foo := t;
END_FUNCTION
PROGRAM main
VAR x : STRING[100]; END_VAR
x := foo('abcdefghij0123456789');
END_PROGRAM

(*@ case global_in_functions  from: rusty global_variables.rs global_variable_can_be_referenced_in_two_functions *)
(*@ expect main.a = 30 *)
(*@ expect main.b = 30 *)
VAR_GLOBAL gX : INT; END_VAR
FUNCTION one : DINT
VAR x : INT; END_VAR
x := 10;
gX := 20;
gX := x + gX;
one := gX;
END_FUNCTION
FUNCTION two : DINT
two := gX;
END_FUNCTION
PROGRAM main
VAR a, b : DINT; END_VAR
a := one(); b := two();
END_PROGRAM

(*@ case global_initial_values  from: rusty global_variables.rs global_variables_with_initialization *)
(*@ expect main.x = 77 *)
(*@ expect main.y = TRUE *)
(*@ expect main.z ~= 9.1415 *)
VAR_GLOBAL gX : INT := 77; gY : BOOL := TRUE; gZ : REAL := 9.1415; END_VAR
PROGRAM main
VAR x : INT; y : BOOL; z : REAL; END_VAR
x := gX; y := gY; z := gZ;
END_PROGRAM

(*@ case constants_from_constants  from: rusty constants.rs constant_values_used_as_initial_values *)
(*@ expect main.i = 1 *)
(*@ expect main.b = TRUE *)
(*@ expect main.f = 2.1543 *)
VAR_GLOBAL CONSTANT cI : DINT := 1; cB : BOOL := TRUE; cF : LREAL := 2.1543; END_VAR
VAR_GLOBAL CONSTANT gI : DINT := cI; gB : BOOL := cB; gF : LREAL := cF; END_VAR
PROGRAM main
VAR i : DINT; b : BOOL; f : LREAL; END_VAR
i := gI; b := gB; f := gF;
END_PROGRAM

(*@ case constant_expressions  from: rusty constants.rs constant_expressions_used_as_initial_values *)
(*@ expect main.i = 10 *)
(*@ expect main.b = TRUE *)
(*@ expect main.f ~= 32.1543 *)
VAR_GLOBAL CONSTANT cI : DINT := 2 * 5; cB : BOOL := (cI - 5 = 5); cF : LREAL := 2.1543 + cI; END_VAR
VAR_GLOBAL CONSTANT gI : DINT := cI; gB : BOOL := cB; gF : LREAL := cF + gI * 2; END_VAR
PROGRAM main
VAR i : DINT; b : BOOL; f : LREAL; END_VAR
i := gI; b := gB; f := gF;
END_PROGRAM

(*@ case constant_expressions_as_case_labels  from: rusty constants.rs constant_expressions_used_in_case_statement *)
(*@ expect main.r = [7, 401, 301, 201, 101] *)
VAR_GLOBAL CONSTANT n1 : DINT := 2; n2 : DINT := 4; n3 : DINT := 8; END_VAR
PROGRAM main
VAR r : ARRAY[1..5] OF DINT; sel : ARRAY[1..5] OF DINT := [777, 12, 16, 8, 3]; k, i : DINT; END_VAR
FOR k := 1 TO 5 DO
    i := sel[k];
    CASE i OF
        1, 2, 3, 4: i := 101;
        n3: i := 201;
        2 * n3: i := 301;
        n2 + n3: i := 401;
    ELSE
        i := 7;
    END_CASE
    r[k] := i;
END_FOR
END_PROGRAM

(*@ case constant_expression_as_array_bound  from: rusty constants.rs constant_expressions_used_in_array_declaration *)
(*@ expect main.i = [10, 11, 30, 31, 50, 51, 70, 71, 90, 91] *)
VAR_GLOBAL CONSTANT TWO : DINT := 2; THREE : DINT := 3; END_VAR
PROGRAM main
VAR i : ARRAY[1 .. (TWO + THREE) * TWO] OF DINT; j : DINT; END_VAR
FOR j := 1 TO 10 BY 2 DO
    i[j] := 10 * j;
    i[j + 1] := 10 * j + 1;
END_FOR
END_PROGRAM
