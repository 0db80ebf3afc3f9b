(* Arithmetic, re-typed in reduced form from RuSTy's tests/correctness/math_operators/
   and arithmetic_functions/ (expected values checked against IEC 61131-3 / TwinCAT). *)

(*@ case literal_sums  from: rusty math_operators/addition.rs adds_in_result_dint_type *)
(*@ expect main = 60 *)
FUNCTION main : DINT
main := 10 + 50;
END_FUNCTION

(*@ case mixed_int_widths  from: rusty math_operators/addition.rs adds_multiple_w_vars_dint_type *)
(*@ expect main = 480 *)
FUNCTION main : DINT
VAR a : INT := 200; b : INT := 20; END_VAR
main := (10 * b) + 50 + 30 + a;
END_FUNCTION

(*@ case real_plus_integers  from: rusty math_operators/addition.rs adds_multiple_w_vars_real_type *)
(*@ expect main ~= 28.0 *)
FUNCTION main : REAL
VAR a : REAL := 20.8; b : REAL := 0.2; END_VAR
main := a + 2 + 5 + b;
END_FUNCTION

(*@ case lreal_plus_integers  from: rusty math_operators/addition.rs adds_multiple_vars_lreal_type *)
(*@ expect main ~= 28.0 *)
FUNCTION main : LREAL
VAR a : LREAL := 20.8; b : LREAL := 0.2; END_VAR
main := a + 2 + 5 + b;
END_FUNCTION

(*@ case real_literals_stored_in_dint  from: rusty math_operators/addition.rs store_decimal_addition_in_int *)
(*@ expect main = 12 *)
FUNCTION main : DINT
main := 1.1 + 5.3 + 3.4 + 2.2;
END_FUNCTION

(*@ case lint_near_max  from: rusty math_operators/addition.rs adds_lint_type *)
(*@ expect main = 9223372036854775807 *)
FUNCTION main : LINT
main := 9223372036854775806 + 1;
END_FUNCTION

(*@ case sint_literal_sum  from: rusty math_operators/addition.rs adds_sint_type *)
(*@ expect main = 127 *)
FUNCTION main : SINT
main := 126 + 1;
END_FUNCTION

(*@ case ulint_literal_sum  from: rusty math_operators/addition.rs adds_ulint_type *)
(*@ expect main = 34843591080 *)
FUNCTION main : ULINT
main := 34559834657 + 283756423;
END_FUNCTION

(*@ case udint_literal_sum  from: rusty math_operators/addition.rs adds_udint_type *)
(*@ expect main = 2147483647 *)
FUNCTION main : UDINT
main := 2147483642 + 5;
END_FUNCTION

(*@ case uint_usint_literal_sums  from: rusty math_operators/addition.rs adds_uint_type *)
(*@ expect main = 32767 *)
FUNCTION main : UINT
main := 32760 + 7;
END_FUNCTION

(*@ case time_plus_integer  from: rusty math_operators/addition.rs adds_time_basic *)
(*@ na RuSTy's TIME is an integer of ns (T#25s + 10 adds 10 ns); TwinCAT's is ms and refuses TIME + an untyped integer in strict typing *)

(*@ case date_arithmetic_in_ns  from: rusty math_operators/addition.rs add_date_basic *)
(*@ na RuSTy's DATE/DT/TOD are ns integers; ours (TwinCAT's) are seconds / ms: different numbers by representation *)

(*@ case array_elements_summed  from: rusty math_operators/addition.rs adds_array_basic *)
(*@ expect main = 36 *)
FUNCTION main : DINT
VAR a : ARRAY[1..20] OF INT; b : ARRAY[0..8] OF INT := [1, 2, 3, 4, 5, 6, 7, 8, 9]; END_VAR
a[20] := 20;
main := a[20] + b[5] + 10;
END_FUNCTION

(*@ case integer_division_truncates  from: rusty math_operators/division.rs int_division_in_result *)
(*@ expect main = 300 *)
FUNCTION main : DINT
main := (10 / 3) * 100;
END_FUNCTION

(*@ case real_division_then_scaled  from: rusty math_operators/division.rs real_division_in_result *)
(*@ expect main = 333 *)
FUNCTION main : DINT
main := (REAL#10 / 3) * 100;
END_FUNCTION

(*@ case real_quotient_stored_in_dint  from: rusty math_operators/division.rs subs_vars_real_type *)
(*@ expect main = 35 *)
FUNCTION main : DINT
VAR a : REAL := 70.8; b : REAL := 2.0; END_VAR
main := a / b;
END_FUNCTION

(*@ case lreal_chain_division  from: rusty math_operators/division.rs division_multiple_vars_lreal_type *)
(*@ expect main ~= 34.666666666666664 *)
FUNCTION main : LREAL
VAR a : LREAL := 20.8; b : LREAL := 0.2; END_VAR
main := a / 3 / b;
END_FUNCTION

(*@ case lint_max_halved  from: rusty math_operators/division.rs division_lint_type *)
(*@ expect main = 4611686018427387903 *)
FUNCTION main : LINT
main := 9223372036854775807 / 2;
END_FUNCTION

(*@ case sint_result_of_a_wider_literal  from: rusty math_operators/division.rs division_sint_type *)
(*@ expect main = 125 *)
FUNCTION main : SINT
main := 250 / 2;
END_FUNCTION

(*@ case ulint_udint_uint_divisions  from: rusty math_operators/division.rs division_udint_type *)
(*@ expect main = 2073741821 *)
FUNCTION main : UDINT
main := 4147483642 / 2;
END_FUNCTION

(*@ case uint_division  from: rusty math_operators/division.rs division_uint_type *)
(*@ expect main = 32001 *)
FUNCTION main : UINT
main := 64002 / 2;
END_FUNCTION

(*@ case time_halved  from: rusty math_operators/division.rs division_time_basic *)
(*@ expect main ~= 12.5 *)
FUNCTION main : TIME
VAR t : TIME := T#25s; END_VAR
main := t / 2;
END_FUNCTION

(*@ case array_element_divided  from: rusty math_operators/division.rs division_array_basic *)
(*@ expect main = 2 *)
FUNCTION main : DINT
VAR a : ARRAY[1..20] OF INT; END_VAR
a[20] := 20;
main := a[20] / 10;
END_FUNCTION

(*@ case lreal_division_by_zero_is_infinite  from: rusty math_operators/division.rs real_division_by_zero *)
(*@ na RuSTy gives IEEE +inf; TwinCAT stops the task on any division by zero, REAL and LREAL too (Beckhoff, DIV operator): ours fails with StRuntimeError, see real_division_by_zero_fails *)

(*@ case real_division_by_zero_fails  from: rusty math_operators/division.rs real_division_by_zero (TwinCAT reading) *)
(*@ fails *)
(*@ expect main.r = 0.0 *)
PROGRAM main
VAR r : LREAL; zero : LREAL; END_VAR
r := 1.0 / zero;
END_PROGRAM

(*@ case mixed_integer_expression  from: rusty math_operators/mixed.rs math_mixed *)
(*@ expect main = 0 *)
FUNCTION main : DINT
main := (6 * 100) + (600 / 6) - 500 + (200 / 20) - 210;
END_FUNCTION

(*@ case mixed_real_expression  from: rusty math_operators/mixed.rs math_mixed_decimals *)
(*@ expect main ~= 35.0 *)
FUNCTION main : REAL
VAR a : REAL := 1.2; b : REAL := 5.5; END_VAR
main := (6 * b) + (a / 2) - 0.2 + (b / 2) - 1.15;
END_FUNCTION

(*@ case lint_mixed_literals  from: rusty math_operators/mixed.rs mixed_math_lint_type *)
(*@ expect main = 7897639689946 *)
FUNCTION main : LINT
main := 3948576349876 * 2 - 6548700 + 987077788 / 2;
END_FUNCTION

(*@ case sint_mixed_literals  from: rusty math_operators/mixed.rs mixed_math_sint_type *)
(*@ expect main = 127 *)
FUNCTION main : SINT
main := 50 * 2 + 27 - 8 + 16 / 2;
END_FUNCTION

(*@ case udint_mixed_literals  from: rusty math_operators/mixed.rs mixed_math_udint_type *)
(*@ expect main = 1101259630 *)
FUNCTION main : UDINT
main := 5555 * 222 + 27000 - 80 + 2199999000 / 2;
END_FUNCTION

(*@ case uint_mixed_literals  from: rusty math_operators/mixed.rs mixed_math_uint_type *)
(*@ expect main = 4571 *)
FUNCTION main : UINT
main := 9867 * 10 + 870 - 95000 + 125 / 4;
END_FUNCTION

(*@ case usint_mixed_literals  from: rusty math_operators/mixed.rs mixed_math_usint_type *)
(*@ expect main = 100 *)
FUNCTION main : USINT
main := 123 * 8 + 210 - 1115 + 126 / 6;
END_FUNCTION

(*@ case time_mixed  from: rusty math_operators/mixed.rs mixed_math_time_basic *)
(*@ expect main ~= 4.0 *)
FUNCTION main : TIME
VAR a : TIME := T#5s; b : TIME := T#6s; c : TIME := T#10s; END_VAR
main := a + b * 3 / 2 - c;
END_FUNCTION

(*@ case lreal_mixed  from: rusty math_operators/mixed.rs lreal_mixed_decimals *)
(*@ expect main ~= 11.36 *)
FUNCTION main : LREAL
VAR a : LREAL := 1.2; b : LREAL := 5.5; END_VAR
main := (2 * b) + (a / 3) - 0.8 + (b / 2) - 1.99;
END_FUNCTION

(*@ case array_mixed  from: rusty math_operators/mixed.rs mixed_array_math_basic *)
(*@ expect main = 165 *)
FUNCTION main : DINT
VAR a : ARRAY[1..10] OF INT; END_VAR
a[3] := 20; a[4] := 11; a[5] := 15; a[6] := 60; a[7] := 3;
main := a[3] + a[5] * a[4] - a[6] / a[7];
END_FUNCTION

(*@ case expt_integers  from: rusty math_operators/expt_tests.rs int_to_int_expt *)
(*@ expect main = 8 *)
FUNCTION main : DINT
main := 2 ** 3;
END_FUNCTION

(*@ case expt_int_to_real  from: rusty math_operators/expt_tests.rs int_to_real_expt *)
(*@ expect main ~= 1.4142135 *)
FUNCTION main : REAL
main := 2 ** REAL#0.5;
END_FUNCTION

(*@ case expt_real_to_real  from: rusty math_operators/expt_tests.rs real_to_real_expt *)
(*@ expect main ~= 1.0717734 *)
FUNCTION main : REAL
main := REAL#2 ** REAL#0.1;
END_FUNCTION

(*@ case expt_real_to_int  from: rusty math_operators/expt_tests.rs real_to_int_expt *)
(*@ expect main ~= 9.0 *)
FUNCTION main : REAL
main := REAL#3.0 ** 2;
END_FUNCTION

(*@ case expt_lreal_to_real  from: rusty math_operators/expt_tests.rs lreal_to_real_expt *)
(*@ expect main ~= 1.2457309396155174 *)
FUNCTION main : LREAL
main := LREAL#3 ** REAL#0.2;
END_FUNCTION

(*@ case expt_real_to_lreal  from: rusty math_operators/expt_tests.rs real_to_lreal_expt *)
(*@ expect main ~= 1.515716566510398 *)
FUNCTION main : LREAL
main := REAL#4 ** LREAL#0.3;
END_FUNCTION
