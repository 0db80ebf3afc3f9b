(* Conversions, re-typed in reduced form from RuSTy's lit tests
   (tests/lit/single/conversion/). *)

(*@ case to_sint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_SINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_SINT(SINT#10);
r[2] := TO_SINT(USINT#10);
r[3] := TO_SINT(INT#10);
r[4] := TO_SINT(UINT#10);
r[5] := TO_SINT(DINT#10);
r[6] := TO_SINT(UDINT#10);
r[7] := TO_SINT(LINT#10);
r[8] := TO_SINT(ULINT#10);
r[9] := TO_SINT(REAL#10.0);
r[10] := TO_SINT(LREAL#10.0);
r[11] := TO_SINT(BOOL#FALSE);
r[12] := TO_SINT(BOOL#TRUE);
r[13] := TO_SINT(BYTE#10);
r[14] := TO_SINT(WORD#10);
r[15] := TO_SINT(DWORD#10);
r[16] := TO_SINT(LWORD#10);
END_PROGRAM

(*@ case to_usint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_USINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_USINT(SINT#10);
r[2] := TO_USINT(USINT#10);
r[3] := TO_USINT(INT#10);
r[4] := TO_USINT(UINT#10);
r[5] := TO_USINT(DINT#10);
r[6] := TO_USINT(UDINT#10);
r[7] := TO_USINT(LINT#10);
r[8] := TO_USINT(ULINT#10);
r[9] := TO_USINT(REAL#10.0);
r[10] := TO_USINT(LREAL#10.0);
r[11] := TO_USINT(BOOL#FALSE);
r[12] := TO_USINT(BOOL#TRUE);
r[13] := TO_USINT(BYTE#10);
r[14] := TO_USINT(WORD#10);
r[15] := TO_USINT(DWORD#10);
r[16] := TO_USINT(LWORD#10);
END_PROGRAM

(*@ case to_int_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_INT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_INT(SINT#10);
r[2] := TO_INT(USINT#10);
r[3] := TO_INT(INT#10);
r[4] := TO_INT(UINT#10);
r[5] := TO_INT(DINT#10);
r[6] := TO_INT(UDINT#10);
r[7] := TO_INT(LINT#10);
r[8] := TO_INT(ULINT#10);
r[9] := TO_INT(REAL#10.0);
r[10] := TO_INT(LREAL#10.0);
r[11] := TO_INT(BOOL#FALSE);
r[12] := TO_INT(BOOL#TRUE);
r[13] := TO_INT(BYTE#10);
r[14] := TO_INT(WORD#10);
r[15] := TO_INT(DWORD#10);
r[16] := TO_INT(LWORD#10);
END_PROGRAM

(*@ case to_uint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_UINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_UINT(SINT#10);
r[2] := TO_UINT(USINT#10);
r[3] := TO_UINT(INT#10);
r[4] := TO_UINT(UINT#10);
r[5] := TO_UINT(DINT#10);
r[6] := TO_UINT(UDINT#10);
r[7] := TO_UINT(LINT#10);
r[8] := TO_UINT(ULINT#10);
r[9] := TO_UINT(REAL#10.0);
r[10] := TO_UINT(LREAL#10.0);
r[11] := TO_UINT(BOOL#FALSE);
r[12] := TO_UINT(BOOL#TRUE);
r[13] := TO_UINT(BYTE#10);
r[14] := TO_UINT(WORD#10);
r[15] := TO_UINT(DWORD#10);
r[16] := TO_UINT(LWORD#10);
END_PROGRAM

(*@ case to_dint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_DINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_DINT(SINT#10);
r[2] := TO_DINT(USINT#10);
r[3] := TO_DINT(INT#10);
r[4] := TO_DINT(UINT#10);
r[5] := TO_DINT(DINT#10);
r[6] := TO_DINT(UDINT#10);
r[7] := TO_DINT(LINT#10);
r[8] := TO_DINT(ULINT#10);
r[9] := TO_DINT(REAL#10.0);
r[10] := TO_DINT(LREAL#10.0);
r[11] := TO_DINT(BOOL#FALSE);
r[12] := TO_DINT(BOOL#TRUE);
r[13] := TO_DINT(BYTE#10);
r[14] := TO_DINT(WORD#10);
r[15] := TO_DINT(DWORD#10);
r[16] := TO_DINT(LWORD#10);
END_PROGRAM

(*@ case to_lint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_LINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_LINT(SINT#10);
r[2] := TO_LINT(USINT#10);
r[3] := TO_LINT(INT#10);
r[4] := TO_LINT(UINT#10);
r[5] := TO_LINT(DINT#10);
r[6] := TO_LINT(UDINT#10);
r[7] := TO_LINT(LINT#10);
r[8] := TO_LINT(ULINT#10);
r[9] := TO_LINT(REAL#10.0);
r[10] := TO_LINT(LREAL#10.0);
r[11] := TO_LINT(BOOL#FALSE);
r[12] := TO_LINT(BOOL#TRUE);
r[13] := TO_LINT(BYTE#10);
r[14] := TO_LINT(WORD#10);
r[15] := TO_LINT(DWORD#10);
r[16] := TO_LINT(LWORD#10);
END_PROGRAM

(*@ case to_ulint_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_ULINT) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_ULINT(SINT#10);
r[2] := TO_ULINT(USINT#10);
r[3] := TO_ULINT(INT#10);
r[4] := TO_ULINT(UINT#10);
r[5] := TO_ULINT(DINT#10);
r[6] := TO_ULINT(UDINT#10);
r[7] := TO_ULINT(LINT#10);
r[8] := TO_ULINT(ULINT#10);
r[9] := TO_ULINT(REAL#10.0);
r[10] := TO_ULINT(LREAL#10.0);
r[11] := TO_ULINT(BOOL#FALSE);
r[12] := TO_ULINT(BOOL#TRUE);
r[13] := TO_ULINT(BYTE#10);
r[14] := TO_ULINT(WORD#10);
r[15] := TO_ULINT(DWORD#10);
r[16] := TO_ULINT(LWORD#10);
END_PROGRAM

(*@ case to_byte_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_BYTE) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_BYTE(SINT#10);
r[2] := TO_BYTE(USINT#10);
r[3] := TO_BYTE(INT#10);
r[4] := TO_BYTE(UINT#10);
r[5] := TO_BYTE(DINT#10);
r[6] := TO_BYTE(UDINT#10);
r[7] := TO_BYTE(LINT#10);
r[8] := TO_BYTE(ULINT#10);
r[9] := TO_BYTE(REAL#10.0);
r[10] := TO_BYTE(LREAL#10.0);
r[11] := TO_BYTE(BOOL#FALSE);
r[12] := TO_BYTE(BOOL#TRUE);
r[13] := TO_BYTE(BYTE#10);
r[14] := TO_BYTE(WORD#10);
r[15] := TO_BYTE(DWORD#10);
r[16] := TO_BYTE(LWORD#10);
END_PROGRAM

(*@ case to_word_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_WORD) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_WORD(SINT#10);
r[2] := TO_WORD(USINT#10);
r[3] := TO_WORD(INT#10);
r[4] := TO_WORD(UINT#10);
r[5] := TO_WORD(DINT#10);
r[6] := TO_WORD(UDINT#10);
r[7] := TO_WORD(LINT#10);
r[8] := TO_WORD(ULINT#10);
r[9] := TO_WORD(REAL#10.0);
r[10] := TO_WORD(LREAL#10.0);
r[11] := TO_WORD(BOOL#FALSE);
r[12] := TO_WORD(BOOL#TRUE);
r[13] := TO_WORD(BYTE#10);
r[14] := TO_WORD(WORD#10);
r[15] := TO_WORD(DWORD#10);
r[16] := TO_WORD(LWORD#10);
END_PROGRAM

(*@ case to_dword_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_DWORD) *)
(*@ expect main.r = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 0, 1, 10, 10, 10, 10] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LINT; END_VAR
r[1] := TO_DWORD(SINT#10);
r[2] := TO_DWORD(USINT#10);
r[3] := TO_DWORD(INT#10);
r[4] := TO_DWORD(UINT#10);
r[5] := TO_DWORD(DINT#10);
r[6] := TO_DWORD(UDINT#10);
r[7] := TO_DWORD(LINT#10);
r[8] := TO_DWORD(ULINT#10);
r[9] := TO_DWORD(REAL#10.0);
r[10] := TO_DWORD(LREAL#10.0);
r[11] := TO_DWORD(BOOL#FALSE);
r[12] := TO_DWORD(BOOL#TRUE);
r[13] := TO_DWORD(BYTE#10);
r[14] := TO_DWORD(WORD#10);
r[15] := TO_DWORD(DWORD#10);
r[16] := TO_DWORD(LWORD#10);
END_PROGRAM

(*@ case to_real_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_REAL) *)
(*@ expect main.r = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 0.0, 1.0, 10.0, 10.0, 10.0, 10.0] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LREAL; END_VAR
r[1] := TO_REAL(SINT#10);
r[2] := TO_REAL(USINT#10);
r[3] := TO_REAL(INT#10);
r[4] := TO_REAL(UINT#10);
r[5] := TO_REAL(DINT#10);
r[6] := TO_REAL(UDINT#10);
r[7] := TO_REAL(LINT#10);
r[8] := TO_REAL(ULINT#10);
r[9] := TO_REAL(REAL#10.0);
r[10] := TO_REAL(LREAL#10.0);
r[11] := TO_REAL(BOOL#FALSE);
r[12] := TO_REAL(BOOL#TRUE);
r[13] := TO_REAL(BYTE#10);
r[14] := TO_REAL(WORD#10);
r[15] := TO_REAL(DWORD#10);
r[16] := TO_REAL(LWORD#10);
END_PROGRAM

(*@ case to_lreal_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_LREAL) *)
(*@ expect main.r = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 0.0, 1.0, 10.0, 10.0, 10.0, 10.0] *)
PROGRAM main
VAR r : ARRAY[1..16] OF LREAL; END_VAR
r[1] := TO_LREAL(SINT#10);
r[2] := TO_LREAL(USINT#10);
r[3] := TO_LREAL(INT#10);
r[4] := TO_LREAL(UINT#10);
r[5] := TO_LREAL(DINT#10);
r[6] := TO_LREAL(UDINT#10);
r[7] := TO_LREAL(LINT#10);
r[8] := TO_LREAL(ULINT#10);
r[9] := TO_LREAL(REAL#10.0);
r[10] := TO_LREAL(LREAL#10.0);
r[11] := TO_LREAL(BOOL#FALSE);
r[12] := TO_LREAL(BOOL#TRUE);
r[13] := TO_LREAL(BYTE#10);
r[14] := TO_LREAL(WORD#10);
r[15] := TO_LREAL(DWORD#10);
r[16] := TO_LREAL(LWORD#10);
END_PROGRAM

(*@ case to_bool_of_every_type  from: rusty lit/single/conversion/to_num.st (TO_BOOL) *)
(*@ expect main.r = [FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, FALSE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE, TRUE] *)
PROGRAM main
VAR r : ARRAY[1..42] OF BOOL; END_VAR
r[1] := TO_BOOL(SINT#0);
r[2] := TO_BOOL(USINT#0);
r[3] := TO_BOOL(INT#0);
r[4] := TO_BOOL(UINT#0);
r[5] := TO_BOOL(DINT#0);
r[6] := TO_BOOL(UDINT#0);
r[7] := TO_BOOL(LINT#0);
r[8] := TO_BOOL(ULINT#0);
r[9] := TO_BOOL(REAL#0.0);
r[10] := TO_BOOL(LREAL#0.0);
r[11] := TO_BOOL(BYTE#0);
r[12] := TO_BOOL(WORD#0);
r[13] := TO_BOOL(DWORD#0);
r[14] := TO_BOOL(LWORD#0);
r[15] := TO_BOOL(SINT#1);
r[16] := TO_BOOL(USINT#1);
r[17] := TO_BOOL(INT#1);
r[18] := TO_BOOL(UINT#1);
r[19] := TO_BOOL(DINT#1);
r[20] := TO_BOOL(UDINT#1);
r[21] := TO_BOOL(LINT#1);
r[22] := TO_BOOL(ULINT#1);
r[23] := TO_BOOL(REAL#1.0);
r[24] := TO_BOOL(LREAL#1.0);
r[25] := TO_BOOL(BYTE#1);
r[26] := TO_BOOL(WORD#1);
r[27] := TO_BOOL(DWORD#1);
r[28] := TO_BOOL(LWORD#1);
r[29] := TO_BOOL(SINT#5);
r[30] := TO_BOOL(USINT#5);
r[31] := TO_BOOL(INT#5);
r[32] := TO_BOOL(UINT#5);
r[33] := TO_BOOL(DINT#5);
r[34] := TO_BOOL(UDINT#5);
r[35] := TO_BOOL(LINT#5);
r[36] := TO_BOOL(ULINT#5);
r[37] := TO_BOOL(REAL#5.0);
r[38] := TO_BOOL(LREAL#5.0);
r[39] := TO_BOOL(BYTE#5);
r[40] := TO_BOOL(WORD#5);
r[41] := TO_BOOL(DWORD#5);
r[42] := TO_BOOL(LWORD#5);
END_PROGRAM

(*@ case real_trunc_to_integers  from: rusty lit/single/conversion/real_trunc_int.st *)
(*@ expect main.r = [5, 5, 5, 5, 5, 5, 5, 5, -5, -5, -5, -5] *)
PROGRAM main
VAR r : ARRAY[1..12] OF LINT; END_VAR
r[1] := REAL_TRUNC_SINT(5.6); r[2] := REAL_TRUNC_USINT(5.6); r[3] := REAL_TRUNC_INT(5.6);
r[4] := REAL_TRUNC_UINT(5.6); r[5] := REAL_TRUNC_DINT(5.6); r[6] := REAL_TRUNC_UDINT(5.6);
r[7] := REAL_TRUNC_LINT(5.6); r[8] := REAL_TRUNC_ULINT(5.6);
r[9] := REAL_TRUNC_SINT(-5.6); r[10] := REAL_TRUNC_INT(-5.6); r[11] := REAL_TRUNC_DINT(-5.6);
r[12] := REAL_TRUNC_LINT(-5.6);
END_PROGRAM

(*@ case repeated_initial_values_in_an_array_type  from: rusty lit/single/init/array_multiplied_mixed_init.st *)
(*@ expect main.r = [10, 10, 10, 10, 10, 20, 20, 20, 99, 100] *)
TYPE tarr : ARRAY[0..9] OF DINT := [5(10), 3(20), 99, 100]; END_TYPE
PROGRAM main
VAR r : tarr; END_VAR
END_PROGRAM

(*@ case array_of_structs_initial_list  from: rusty lit/single/init/array_of_structs_init.st *)
(*@ expect main.r = [1, 2, 3, 4] *)
TYPE Point : STRUCT x : DINT; y : DINT; END_STRUCT END_TYPE
PROGRAM main
VAR p : ARRAY[0..1] OF Point := [(x := 1, y := 2), (x := 3, y := 4)]; r : ARRAY[1..4] OF DINT; END_VAR
r[1] := p[0].x; r[2] := p[0].y; r[3] := p[1].x; r[4] := p[1].y;
END_PROGRAM

(*@ case time_functions  from: rusty lit/single/builtin/datetime_arithmetic_time.st *)
(*@ expect main.r = [8.0, 7.0, 1.5, 0.25] *)
(*@ expect main.ok = TRUE *)
PROGRAM main
VAR t1 : TIME := T#5s; t2 : TIME := T#3s; r : ARRAY[1..4] OF TIME; ok : BOOL; END_VAR
r[1] := ADD_TIME(t1, t2);
r[2] := SUB_TIME(T#10s, t2);
r[3] := MUL_TIME(T#500ms, 3);
r[4] := DIV_TIME(T#1s, 4);
ok := ADD_TIME(t1, t2) = T#8s;
END_PROGRAM

(*@ case var_input_initial_values_of_a_program  from: rusty lit/single/init/var_input_with_init.st *)
(*@ expect TestVarInput.result = 42 *)
(*@ expect TestVarInput.s = 'hello' *)
PROGRAM TestVarInput
VAR_INPUT x : INT := 42; s : STRING := 'hello'; END_VAR
VAR result : INT; END_VAR
result := x;
END_PROGRAM

(*@ case mux_with_a_formal_selector  from: rusty lit/single/builtin/mux_arguments.st *)
(*@ na MUX(K := 1, x, y), a formal argument before positional ones, is RuSTy's; IEC calls are all formal or all positional *)

(*@ case mux_positional_and_widened  from: rusty lit/single/builtin/mux_arguments.st (positional calls) *)
(*@ expect main.a = 7331 *)
(*@ expect main.c = 42 *)
(*@ expect main.lr = -1.0 *)
PROGRAM main
VAR x : DINT := 9; y : DINT := 7331; z : DINT := 42; n : DINT := -1; a, c : DINT; lr : LREAL; END_VAR
a := MUX(1, x, y);
c := MUX(2, x, y, z);
lr := MUX(0, n, x);
END_PROGRAM
