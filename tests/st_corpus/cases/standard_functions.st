(* Operators as functions and comparison functions: re-typed in reduced form from RuSTy's
   tests/correctness/arithmetic_functions/operator_forms.rs, comparison_functions/*.rs and
   sums.rs. *)

(*@ case mod_function_widens  from: rusty arithmetic_functions/operator_forms.rs builtin_mod_function_form_widens_its_result *)
(*@ expect main.r = [-17, 255, 302, -17, -17] *)
PROGRAM main
VAR r : ARRAY[1..5] OF LINT; END_VAR
r[1] := MOD(SINT#-17, UINT#256);
r[2] := MOD(USINT#255, UINT#256);
r[3] := MOD(SINT#17, LINT#5) + LINT#300;
r[4] := MOD(IN2 := UINT#256, IN1 := SINT#-17);
r[5] := MOD(IN1 := (SINT#-17), IN2 := UINT#256);
END_PROGRAM

(*@ case mod_positional_after_formal  from: rusty arithmetic_functions/operator_forms.rs (MOD(IN2 := UINT#256, SINT#-17)) *)
(*@ na a positional argument after a formal one is RuSTy's; IEC 61131-3 calls are all formal or all positional *)

(*@ case sizeof_of_mod  from: rusty arithmetic_functions/operator_forms.rs (SIZEOF(MOD(...))) *)
(*@ na SIZEOF is not supported here (README: not supported, with pointers) *)

(*@ case bitwise_functions_of_mixed_widths  from: rusty arithmetic_functions/operator_forms.rs builtin_bitwise_function_forms_accept_mixed_bit_string_widths *)
(*@ expect main = TRUE *)
FUNCTION main : BOOL
main := (AND(BYTE#16#FF, WORD#16#0F, DWORD#16#0A) = DWORD#16#0A)
    AND (OR(BYTE#1, WORD#256, DWORD#65536) = DWORD#65793)
    AND (XOR(BYTE#16#FF, WORD#16#FF, DWORD#0) = DWORD#0);
END_FUNCTION

(*@ case mod_function_and_operator  from: rusty arithmetic_functions/operator_forms.rs builtin_mod_function_form_matches_operator_form *)
(*@ expect main = 22 *)
FUNCTION main : DINT
main := MOD(17, 5) * 10 + (17 MOD 5);
END_FUNCTION

(*@ case variadic_logic_functions  from: rusty arithmetic_functions/operator_forms.rs builtin_and/or/xor_function_form_is_variadic... *)
(*@ expect main.a = TRUE *)
(*@ expect main.o = TRUE *)
(*@ expect main.x = TRUE *)
PROGRAM main
VAR a, o, x : BOOL; END_VAR
a := AND(TRUE, TRUE, TRUE) AND (TRUE AND TRUE);
o := OR(FALSE, FALSE, TRUE) AND (FALSE OR TRUE);
x := XOR(TRUE, FALSE, TRUE) = (TRUE XOR FALSE XOR TRUE);
END_PROGRAM

(*@ case parenthesised_function_forms  from: rusty arithmetic_functions/operator_forms.rs parenthesized_mod_function_form_executes..., parenthesized_bitwise_function_forms_execute *)
(*@ expect main.r = [2, 2, 302, -17] *)
(*@ expect main.b = TRUE *)
PROGRAM main
VAR r : ARRAY[1..4] OF LINT; b : BOOL; END_VAR
r[1] := (MOD(17, 5));
r[2] := (((MOD(17, 5))));
r[3] := (MOD(SINT#17, LINT#5)) + LINT#300;
r[4] := ((MOD(IN1 := SINT#-17, IN2 := UINT#256)));
b := ((AND(BYTE#16#FF, WORD#16#0F, DWORD#16#0A)) = DWORD#16#0A)
    AND (((OR(BYTE#1, WORD#256, DWORD#65536))) = DWORD#65793)
    AND (AND(TRUE, (OR(FALSE, TRUE)), ((XOR(TRUE, FALSE)))))
    AND (((XOR(TRUE, TRUE, TRUE))));
END_PROGRAM

(*@ case gt_chains  from: rusty comparison_functions/greater_than.rs *)
(*@ expect main.r = [TRUE, FALSE, TRUE, FALSE, TRUE] *)
PROGRAM main
VAR r : ARRAY[1..5] OF BOOL; i1, i2, i3 : DINT; r1, r2, r3 : REAL; END_VAR
i1 := 3; i2 := 2; i3 := 1; r[1] := GT(i1, i2, i3);
i3 := 3; r[2] := GT(i1, i2, i3);
r1 := 3.0; r2 := 2.9; r3 := 2.8; r[3] := GT(r1, r2, r3);
r3 := 3.2; r[4] := GT(r1, r2, r3);
i1 := 5; r1 := 4.5; r2 := 3.2; r[5] := GT(i1, r1, r2);
END_PROGRAM

(*@ case multiplication_order  from: rusty sums.rs order_of_operations_mul *)
(*@ expect main = 10 *)
FUNCTION main : DINT
main := 10 * 10 / 5 / 2;
END_FUNCTION
