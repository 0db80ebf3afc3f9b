(* Initial values, re-typed in reduced form from RuSTy's tests/correctness/initial_values.rs. *)

(*@ case program_members_read_from_another_program  from: rusty initial_values.rs initia_values_of_programs_members *)
(*@ expect main.x = 77 *)
(*@ expect main.x_ = 0 *)
(*@ expect main.y = TRUE *)
(*@ expect main.y_ = FALSE *)
(*@ expect main.z ~= 3.1415 *)
(*@ expect main.z_ = 0.0 *)
PROGRAM other
VAR x : DINT := 77; x_ : DINT; y : BOOL := TRUE; y_ : BOOL; z : REAL := 3.1415; z_ : REAL; END_VAR
END_PROGRAM
PROGRAM main
VAR x, x_ : DINT; y, y_ : BOOL; z, z_ : REAL; END_VAR
x := other.x; x_ := other.x_; y := other.y; y_ := other.y_; z := other.z; z_ := other.z_;
END_PROGRAM

(*@ case fb_locals_read_from_outside  from: rusty initial_values.rs initia_values_of_functionblock_members *)
(*@ na RuSTy reads an FB instance's VAR from outside (other.fb.x); TwinCAT allows only its inputs and outputs there, as ours does *)

(*@ case fb_outputs_through_a_program  from: rusty initial_values.rs initia_values_of_functionblock_members (outputs) *)
(*@ expect main.x = 77 *)
(*@ expect main.x_ = 0 *)
(*@ expect main.y = TRUE *)
(*@ expect main.z ~= 3.1415 *)
FUNCTION_BLOCK MyFB
VAR_OUTPUT x : DINT := 77; x_ : DINT; y : BOOL := TRUE; z : REAL := 3.1415; END_VAR
END_FUNCTION_BLOCK
PROGRAM other
VAR fb : MyFB; END_VAR
END_PROGRAM
PROGRAM main
VAR x, x_ : DINT; y : BOOL; z : REAL; END_VAR
x := other.fb.x; x_ := other.fb.x_; y := other.fb.y; z := other.fb.z;
END_PROGRAM

(*@ case function_locals_start_at_their_initial_values  from: rusty initial_values.rs initia_values_of_function_members *)
(*@ expect main.x = 77 *)
(*@ expect main.y = 88 *)
(*@ expect main.z = 99 *)
FUNCTION other : DINT
VAR x : DINT := 77; y : DINT := 88; z : DINT := 99; END_VAR
VAR_INPUT index : INT; END_VAR
IF index = 0 THEN other := x; ELSIF index = 1 THEN other := y; ELSE other := z; END_IF
END_FUNCTION
PROGRAM main
VAR x, y, z : DINT; END_VAR
x := other(index := 0); y := other(index := 1); z := other(index := 2);
END_PROGRAM

(*@ case global_struct_field_defaults  from: rusty initial_values.rs initia_values_of_struct_type_members *)
(*@ expect main.x = 77 *)
(*@ expect main.x_ = 0 *)
(*@ expect main.y = TRUE *)
(*@ expect main.z ~= 3.1415 *)
TYPE MyStruct : STRUCT x : DINT := 77; x_ : DINT; y : BOOL := TRUE; z : REAL := 3.1415; END_STRUCT END_TYPE
VAR_GLOBAL other : MyStruct; END_VAR
PROGRAM main
VAR x, x_ : DINT; y : BOOL; z : REAL; END_VAR
x := other.x; x_ := other.x_; y := other.y; z := other.z;
END_PROGRAM

(*@ case alias_type_defaults  from: rusty initial_values.rs initia_values_of_alias_type *)
(*@ expect main.x = 7 *)
(*@ expect main.x_ = 8 *)
(*@ expect main.y = TRUE *)
(*@ expect main.y_ = FALSE *)
(*@ expect main.z ~= 5.67 *)
(*@ expect main.z_ ~= 1.23 *)
TYPE MyInt : DINT := 7; END_TYPE
TYPE MyBool : BOOL := TRUE; END_TYPE
TYPE MyReal : REAL := 5.67; END_TYPE
VAR_GLOBAL gx : MyInt; gxx : MyInt := 8; gy : MyBool; gyy : MyBool := FALSE; gz : MyReal; gzz : MyReal := 1.23; END_VAR
PROGRAM main
VAR x, x_ : DINT; y, y_ : BOOL; z, z_ : REAL; END_VAR
x := gx; x_ := gxx; y := gy; y_ := gyy; z := gz; z_ := gzz;
END_PROGRAM
