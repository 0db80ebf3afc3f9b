(* Functions, FB instances, structs, enumerations: re-typed in reduced form from RuSTy's
   tests/correctness/functions.rs and custom_datatypes.rs. *)

(*@ case user_function_positional  from: rusty functions.rs max_function *)
(*@ expect main.r1 = 7 *)
(*@ expect main.r2 = 9 *)
FUNCTION MyMax : DINT
VAR_INPUT a : INT; b : INT; END_VAR
IF a > b THEN MyMax := a; ELSE MyMax := b; END_IF
END_FUNCTION
PROGRAM main
VAR r1, r2 : DINT; END_VAR
r1 := MyMax(4, 7);
r2 := MyMax(9, -2);
END_PROGRAM

(*@ case nested_calls  from: rusty functions.rs nested_function_call *)
(*@ expect main = 1000 *)
FUNCTION bar : DINT
VAR_INPUT x : DINT; END_VAR
bar := x;
END_FUNCTION
FUNCTION foo : DINT
VAR_INPUT y : DINT; END_VAR
foo := y;
END_FUNCTION
FUNCTION main : DINT
main := foo(bar(1000));
END_FUNCTION

(*@ case or_short_circuit  from: rusty functions.rs test_or_sideeffects *)
(*@ na RuSTy short-circuits OR and AND (31); TwinCAT evaluates every operand of OR/AND (only OR_ELSE/AND_THEN short-circuit): see or_and_evaluate_all_operands *)

(*@ case or_and_evaluate_all_operands  from: rusty functions.rs test_or_sideeffects, test_and_sideeffects (TwinCAT reading) *)
(*@ expect main.n_or = 83 *)
(*@ expect main.n_and = 83 *)
(*@ expect main.n_else = 31 *)
(*@ expect main.n_then = 31 *)
VAR_GLOBAL total : INT; END_VAR
FUNCTION branch : BOOL
VAR_INPUT a : BOOL; b : INT; END_VAR
branch := a;
total := total + b;
END_FUNCTION
PROGRAM main
VAR x : BOOL; n_or, n_and, n_else, n_then : INT; END_VAR
total := 0;
x := branch(TRUE, 1) OR branch(FALSE, 2);
x := branch(FALSE, 10) OR branch(TRUE, 20) OR branch(FALSE, 50);
n_or := total;
total := 0;
x := branch(FALSE, 1) AND branch(TRUE, 2);
x := branch(TRUE, 10) AND branch(FALSE, 20) AND branch(TRUE, 50);
n_and := total;
total := 0;
x := branch(TRUE, 1) OR_ELSE branch(FALSE, 2);
x := branch(FALSE, 10) OR_ELSE branch(TRUE, 20) OR_ELSE branch(FALSE, 50);
n_else := total;
total := 0;
x := branch(FALSE, 1) AND_THEN branch(TRUE, 2);
x := branch(TRUE, 10) AND_THEN branch(FALSE, 20) AND_THEN branch(TRUE, 50);
n_then := total;
END_PROGRAM

(*@ case fb_instances_keep_their_own_state  from: rusty functions.rs function_block_instances_save_state_per_instance *)
(*@ expect main.fi = 2 *)
(*@ expect main.ji = 7 *)
FUNCTION_BLOCK foo
VAR_INPUT i : INT; END_VAR
VAR_OUTPUT o : INT; END_VAR
i := i + 1;
o := i;
END_FUNCTION_BLOCK
PROGRAM main
VAR f, j : foo; fi, ji : INT; END_VAR
f(); f();
j(i := 4); j(); j();
fi := f.o; ji := j.o;
END_PROGRAM

(*@ case program_input_kept_between_calls  from: rusty functions.rs program_instances_save_state_per *)
(*@ cycles 2 *)
(*@ expect main.i = 6 *)
PROGRAM main
VAR_INPUT i : INT := 4; END_VAR
i := i + 1;
END_PROGRAM

(*@ case functions_in_any_order  from: rusty functions.rs functions_can_be_called_out_of_order *)
(*@ expect main.r = 7 *)
FUNCTION foo : INT
foo := bar();
END_FUNCTION
FUNCTION bar : INT
bar := 7;
END_FUNCTION
PROGRAM main
VAR r : INT; END_VAR
r := foo();
END_PROGRAM

(*@ case inputs_of_a_nested_instance_written_from_outside  from: rusty functions.rs function_block_instances_save_state_per_instance_2 *)
(*@ expect main.a = 2 *)
(*@ expect main.b = 4 *)
FUNCTION_BLOCK Baz
VAR_INPUT i : INT; END_VAR
END_FUNCTION_BLOCK
FUNCTION_BLOCK Foo2
VAR_INPUT i : INT; END_VAR
VAR_OUTPUT baz : Baz; END_VAR
END_FUNCTION_BLOCK
PROGRAM main
VAR f, j : Foo2; a, b : INT; END_VAR
f.baz.i := f.baz.i + 1;
f.baz.i := f.baz.i + 1;
j.baz.i := j.baz.i + 1;
j.baz.i := j.baz.i + 1;
j.baz.i := j.baz.i + 1;
j.baz.i := j.baz.i + 1;
a := f.baz.i; b := j.baz.i;
END_PROGRAM

(*@ case struct_fields  from: rusty custom_datatypes.rs using_structs *)
(*@ expect main.s.Field1 = 3 *)
(*@ expect main.s.Field2 = 7 *)
(*@ expect main.s.Field3 = 10 *)
TYPE MyStruct : STRUCT Field1 : BYTE; Field2 : INT; Field3 : DINT; END_STRUCT END_TYPE
PROGRAM main
VAR s : MyStruct; END_VAR
s.Field1 := 3;
s.Field2 := 7;
s.Field3 := s.Field1 + s.Field2;
END_PROGRAM

(*@ case nested_struct_fields  from: rusty custom_datatypes.rs using_nested_structs *)
(*@ expect main.s.str3.f1 = 32 *)
(*@ expect main.s.str3.f2 = 34 *)
(*@ expect main.s.str3.f3 = 36 *)
TYPE Inner : STRUCT f1 : BYTE; f2 : INT; f3 : DINT; END_STRUCT END_TYPE
TYPE Outer : STRUCT str1, str2, str3 : Inner; END_STRUCT END_TYPE
PROGRAM main
VAR s : Outer; END_VAR
s.str1.f1 := 11; s.str1.f2 := 12; s.str1.f3 := 13;
s.str2.f1 := 21; s.str2.f2 := 22; s.str2.f3 := 23;
s.str3.f1 := s.str1.f1 + s.str2.f1;
s.str3.f2 := s.str1.f2 + s.str2.f2;
s.str3.f3 := s.str1.f3 + s.str2.f3;
END_PROGRAM

(*@ case enumeration_values_as_integers  from: rusty custom_datatypes.rs using_enums, using_inline_enums *)
(*@ expect main.a = 1 *)
(*@ expect main.b = 2 *)
(*@ expect main.c = 3 *)
TYPE TrafficLight : (White, Red, Yellow, Green); END_TYPE
PROGRAM main
VAR tf1, tf2 : TrafficLight; tf3 : (White3, Red3, Yellow3, Green3); a, b, c : DINT; END_VAR
tf1 := Red; tf2 := Yellow; tf3 := Green3;
a := tf1; b := tf2; c := tf3;
END_PROGRAM

(*@ case enumerations_with_base_types_and_shared_names  from: rusty custom_datatypes.rs using_duplicate_enums_with_casts *)
(*@ expect main.a = 1 *)
(*@ expect main.b = 11 *)
(*@ expect main.c = 44 *)
TYPE MyEnum : (red := 1, yellow := 2, green := 3) BYTE; END_TYPE
TYPE MyEnum2 : (red := 10, yellow := 11, green := 12) UINT; END_TYPE
TYPE MyEnum3 : (red := 22, yellow := 33, green := 44) DINT; END_TYPE
PROGRAM main
VAR tf1 : MyEnum; tf2 : MyEnum2; tf3 : MyEnum3; a, b, c : DINT; END_VAR
tf1 := MyEnum#red; tf2 := MyEnum2#yellow; tf3 := MyEnum3#green;
a := tf1; b := tf2; c := tf3;
END_PROGRAM

(*@ case enumeration_base_type_first  from: rusty custom_datatypes.rs using_duplicate_enums_with_casts (TYPE E : BYTE (...)) *)
(*@ na the base type before the list (TYPE E : BYTE (a, b)) is RuSTy's/CODESYS's spelling; TwinCAT writes it after the list, as the case above does *)

(*@ case enumerations_in_structs  from: rusty custom_datatypes.rs using_inline_enums_in_structs *)
(*@ expect main.a = 2 *)
(*@ expect main.b = 3 *)
(*@ expect main.c = 2 *)
TYPE TrafficLight : (White, Red, Yellow, Green); END_TYPE
TYPE Lights : STRUCT tf1, tf2, tf3 : TrafficLight; END_STRUCT END_TYPE
PROGRAM main
VAR d : Lights; a, b, c : DINT; END_VAR
d.tf1 := Yellow; d.tf2 := Green; d.tf3 := d.tf1;
a := d.tf1; b := d.tf2; c := d.tf3;
END_PROGRAM

(*@ case arrays_in_structs  from: rusty custom_datatypes.rs using_inline_arrays_in_structs *)
(*@ expect main.d.arr1 = [0, 1, 2, 3] *)
(*@ expect main.d.arr2 = [0, 10, 20, 30, 0, 0, 0, 77] *)
(*@ expect main.d.arr3 = [77, 0, -1] *)
TYPE Arrays : STRUCT arr1 : ARRAY[0..3] OF INT; arr2 : ARRAY[0..7] OF INT; arr3 : ARRAY[0..2] OF INT; END_STRUCT END_TYPE
PROGRAM main
VAR d : Arrays; i : INT; END_VAR
FOR i := 0 TO 3 DO d.arr1[i] := i; d.arr2[i] := i * 10; END_FOR
d.arr2[7] := 77;
d.arr3[0] := d.arr2[7];
d.arr3[2] := -1;
END_PROGRAM

(*@ case array_written_past_its_end  from: rusty custom_datatypes.rs using_arrays *)
(*@ na writes arr[10] of an ARRAY[0..9]: RuSTy does not check; ours stops with an index error (README), TwinCAT with CheckBounds does too *)

(*@ case array_alias_type  from: rusty custom_datatypes.rs using_arrays (inside the bounds) *)
(*@ expect main.arr = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9] *)
TYPE ARR : ARRAY[0..9] OF DINT; END_TYPE
PROGRAM main
VAR arr : ARR; i : INT; END_VAR
FOR i := 0 TO 9 DO arr[i] := i; END_FOR
END_PROGRAM
