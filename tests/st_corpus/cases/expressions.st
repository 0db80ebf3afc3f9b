(* Expressions, re-typed in reduced form from RuSTy's tests/correctness/expressions.rs. *)

(*@ case real_negation  from: rusty expressions.rs real_negation *)
(*@ expect main.a = -2.0 *)
(*@ expect main.b = 2.0 *)
(*@ expect main.c = -3.0 *)
(*@ expect main.d = 3.0 *)
PROGRAM main
VAR a, b : REAL; c, d : LREAL; END_VAR
a := -2.0; b := -a; c := -3.0; d := -c;
END_PROGRAM

(*@ case user_string_equal_overrides  from: rusty expressions.rs equal_comparison_with_arbitrary_datatypes *)
(*@ na RuSTy lowers string = to a user-definable STRING_EQUAL function; in IEC/TwinCAT = compares the strings *)

(*@ case empty_strings_compare  from: rusty expressions.rs equal_comparison_with_arbitrary_datatypes (standard reading) *)
(*@ expect main.r1 = 1 *)
(*@ expect main.r2 = -1 *)
PROGRAM main
VAR r1, r2 : DINT; END_VAR
VAR_TEMP a, b : STRING[1]; END_VAR
IF a = b THEN r1 := 1; ELSE r1 := 0; END_IF
IF a <> b THEN r2 := 1; ELSE r2 := -1; END_IF
END_PROGRAM

(*@ case enum_compared_with_integers  from: rusty expressions.rs enums_can_be_compared *)
(*@ expect main.a = TRUE *)
(*@ expect main.b = TRUE *)
(*@ expect main.c = TRUE *)
TYPE MyEnum : (zero, aa, bb := 7, cc) BYTE; END_TYPE
PROGRAM main
VAR a, b, c : BOOL; END_VAR
VAR_TEMP x : MyEnum := 1; y : MyEnum := bb; z : MyEnum := cc; END_VAR
IF x = aa THEN a := TRUE; END_IF
IF y = 7 THEN b := TRUE; END_IF
IF z = 8 THEN c := TRUE; END_IF
END_PROGRAM

(*@ case ampersand_is_and  from: rusty expressions.rs amp_as_and_correctness_test *)
(*@ expect main.d = TRUE *)
(*@ expect main.e = TRUE *)
PROGRAM main
VAR a, b, c, d, e : BOOL; END_VAR
a := TRUE; b := TRUE; c := FALSE;
IF a & b THEN d := TRUE; END_IF
IF a & NOT c THEN e := TRUE; END_IF
END_PROGRAM
