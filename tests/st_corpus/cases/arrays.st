(* Arrays, re-typed in reduced form from RuSTy's tests/correctness/arrays.rs. *)

(*@ case element_assignments  from: rusty arrays.rs array_assignments *)
(*@ expect main.a = [10, 11, 12, 13, 14] *)
PROGRAM main
VAR a : ARRAY[0..4] OF INT; END_VAR
a[0] := 0 + 10; a[1] := 1 + 10; a[2] := 2 + 10; a[3] := 3 + 10; a[4] := 4 + 10;
END_PROGRAM

(*@ case bounds_from_global_constants  from: rusty arrays.rs array_declaration_using_constants *)
(*@ expect main.a = [10, 11, 12, 13, 14] *)
VAR_GLOBAL CONSTANT
    ONE : INT := 1;
    LEN : INT := 2 * ONE + ONE;
    ARRAY_LEN : INT := LEN + 1;
END_VAR
PROGRAM main
VAR a : ARRAY[ONE - 1 .. ARRAY_LEN] OF INT; END_VAR
a[0] := 10; a[1] := 11; a[2] := 12; a[3] := 13; a[4] := 14;
END_PROGRAM

(*@ case matrix_by_two_indices  from: rusty arrays.rs matrix_array_assignments *)
(*@ expect main.r = 16 *)
(*@ expect main.s = 100 *)
PROGRAM main
VAR x, y : INT; m : ARRAY[0..4, 0..4] OF INT; r, s : INT; END_VAR
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO m[x, y] := x * y; END_FOR END_FOR
r := m[4, 4];
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO s := s + m[x, y]; END_FOR END_FOR
END_PROGRAM

(*@ case reads_then_arithmetic  from: rusty arrays.rs two_dim_array_math *)
(*@ expect main = 25 *)
FUNCTION main : INT
VAR x, y, z : INT; a : ARRAY[0..4, 0..4] OF INT; END_VAR
x := a[0, 1]; y := a[0, 2]; z := a[4, 4];
x := 10; y := 20; z := 5;
main := x + y - z * z / z;
END_FUNCTION

(*@ case three_dims  from: rusty arrays.rs three_dim_array_math *)
(*@ expect main = 15 *)
FUNCTION main : INT
VAR x, y, z : INT; a : ARRAY[0..4, 0..4, 0..4] OF INT; END_VAR
x := a[0, 1, 0]; y := a[0, 2, 3]; z := a[4, 4, 0];
x := 10; y := 20; z := 5;
main := x + y - z * z / z + x - y;
END_FUNCTION

(*@ case array_of_arrays  from: rusty arrays.rs matrix_array_assignments2 *)
(*@ expect main.r = 12 *)
(*@ expect main.s = 100 *)
PROGRAM main
VAR x, y : INT; m : ARRAY[0..4] OF ARRAY[0..4] OF INT; r, s : INT; END_VAR
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO m[x][y] := x * y; END_FOR END_FOR
r := m[3][4];
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO s := s + m[x][y]; END_FOR END_FOR
END_PROGRAM

(*@ case array_of_array_of_arrays  from: rusty arrays.rs cube_array_assignments_array_of_array_of_array *)
(*@ expect main.r = 24 *)
(*@ expect main.s = 1000 *)
PROGRAM main
VAR x, y, z : INT; c : ARRAY[0..4] OF ARRAY[0..4] OF ARRAY[0..4] OF DINT; r, s : DINT; END_VAR
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO FOR z := 0 TO 4 DO c[x][y][z] := x * y * z; END_FOR END_FOR END_FOR
r := c[2][3][4];
FOR x := 0 TO 4 DO FOR y := 0 TO 4 DO FOR z := 0 TO 4 DO s := s + c[x][y][z]; END_FOR END_FOR END_FOR
END_PROGRAM

(*@ case cube_at_variable_indices  from: rusty arrays.rs simple_cube_array_assignments, cube_array_assignments2 *)
(*@ expect main.r = 1 *)
(*@ expect main.q = 77 *)
(*@ expect main.p = 60 *)
PROGRAM main
VAR x, y, z : DINT; c : ARRAY[0..4, 0..4, 0..4] OF DINT; r, q, p : DINT; END_VAR
c[x, y, z] := 1;
x := 4; y := 4; z := 4;
c[x, y, z] := 77;
r := c[0, 0, 0]; q := c[4, 4, 4];
c[2, 3, 4] := (2 + 1) * (3 + 1) * (4 + 1);
p := c[2, 3, 4];
END_PROGRAM

(*@ case element_in_if_and_while  from: rusty arrays.rs two_dim_array_if, two_dim_array_while *)
(*@ expect main = 21 *)
FUNCTION main : INT
VAR y, counter : INT; a : ARRAY[0..4, 0..4] OF INT; END_VAR
a[0, 1] := 10;
y := 20;
IF y > 21 THEN a[4, 4] := 40; ELSIF y < 21 THEN a[4, 4] := 20; END_IF;
WHILE counter = 0 DO counter := counter + 1; END_WHILE
main := a[4, 4] + counter;
END_FUNCTION

(*@ case multi_dim_initial_list_copied_whole  from: rusty arrays.rs initialize_multi_dim_array *)
(*@ expect main.r = 26 *)
(*@ expect main.q = 5 *)
(*@ expect main.p = 9 *)
PROGRAM target
VAR a : ARRAY[0..2, 0..2, 0..2] OF INT := [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26]; END_VAR
END_PROGRAM
PROGRAM main
VAR a : ARRAY[0..2, 0..2, 0..2] OF INT; r, q, p : INT; END_VAR
a := target.a;
r := a[2, 2, 2]; q := a[0, 1, 2]; p := a[1, 0, 0];
END_PROGRAM

(*@ case bool_arrays  from: rusty arrays.rs bool_array_assignments *)
(*@ expect main.b1 = [TRUE, FALSE, TRUE, FALSE, TRUE, FALSE, TRUE, FALSE] *)
(*@ expect main.b2 = [FALSE, TRUE, FALSE, TRUE, FALSE, TRUE, FALSE, TRUE] *)
(*@ expect main.x = 111 *)
PROGRAM main
VAR x : INT; b1 : ARRAY[0..7] OF BOOL := [8(FALSE)]; b2 : ARRAY[0..7] OF BOOL := [8(FALSE)]; END_VAR
x := 111;
b1[0] := TRUE; b1[1] := FALSE; b1[2] := TRUE; b1[3] := FALSE;
b1[4] := TRUE; b1[5] := FALSE; b1[6] := TRUE; b1[7] := FALSE;
b2[7] := TRUE; b2[6] := FALSE; b2[5] := TRUE; b2[4] := FALSE;
b2[3] := TRUE; b2[2] := FALSE; b2[1] := TRUE; b2[0] := FALSE;
END_PROGRAM
