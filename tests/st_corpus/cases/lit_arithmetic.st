(* Integer limits, unsigned operations, shifts: re-typed in reduced form from RuSTy's lit
   tests (tests/lit/single/arithmetic/, builtin/), whose expected values are printed. *)

(*@ case limits_wrap_on_store  from: rusty lit/single/arithmetic/integer_overflow.st *)
(*@ expect main.r = [-128, -32768, -2147483648, -9223372036854775808] *)
(*@ expect main.m = [127, 32767, 2147483647, 9223372036854775807, 255, 65535, 4294967295, 18446744073709551615] *)
PROGRAM main
VAR
    s : SINT := 127; i : INT := 32767; d : DINT := 2147483647; l : LINT := 9223372036854775807;
    us : USINT := 255; ui : UINT := 65535; ud : UDINT := 4294967295; ul : ULINT := 18446744073709551615;
    r : ARRAY[1..4] OF LINT; m : ARRAY[1..8] OF ULINT;
END_VAR
m[1] := s; m[2] := i; m[3] := d; m[4] := l; m[5] := us; m[6] := ui; m[7] := ud; m[8] := ul;
s := s + 1; i := i + 1; d := d + 1; l := l + 1;
us := us + 1; ui := ui + 1; ud := ud + 1; ul := ul + 1;
r[1] := s; r[2] := i; r[3] := d; r[4] := l;
END_PROGRAM

(*@ case unsigned_limits_wrap_on_store  from: rusty lit/single/arithmetic/integer_overflow.st (unsigned half) *)
(*@ expect main.r = [0, 0, 0, 0] *)
PROGRAM main
VAR us : USINT := 255; ui : UINT := 65535; ud : UDINT := 4294967295; ul : ULINT := 18446744073709551615; r : ARRAY[1..4] OF ULINT; END_VAR
us := us + 1; ui := ui + 1; ud := ud + 1; ul := ul + 1;
r[1] := us; r[2] := ui; r[3] := ud; r[4] := ul;
END_PROGRAM

(*@ case unsigned_operands_with_literals  from: rusty lit/single/arithmetic/unsigned_with_literal.st *)
(*@ expect main.r = [2000000000, 3, 1, 2147483647, 0, 9223372036854775807, 4000000001] *)
(*@ expect main.s = [-1, -3] *)
PROGRAM main
VAR
    ud : UDINT := 4000000000; dw : DWORD := 16#FFFFFFFF; ul : ULINT := 18446744073709551615;
    us : USINT := 0; di : DINT := -7; r : ARRAY[1..7] OF ULINT; s : ARRAY[1..2] OF DINT;
END_VAR
r[1] := ud / 2;
r[2] := ud MOD 7;
r[3] := 4000000001 MOD ud;
r[4] := dw / 2;
r[5] := dw MOD 3;
r[6] := ul / 2;
r[7] := ud + 1;
s[1] := us - 1;
s[2] := di / 2;
END_PROGRAM

(*@ case shr_of_byte_and_sint  from: rusty lit/single/builtin/shr_unsigned_byte_logical_shift.st *)
(*@ expect main.b = 125 *)
(*@ expect main.s = -2 *)
PROGRAM main
VAR b : BYTE; s : SINT; END_VAR
b := SHR(BYTE#251, SINT#1);
s := SHR(SINT#-4, SINT#1);
END_PROGRAM

(*@ case real_to_int_out_of_range  from: rusty lit/single/arithmetic/integer_overflow_with_real_cast.st *)
(*@ na REAL_TO_INT(70_000.4): RuSTy saturates (32767); ours rounds and narrows two's complement like every conversion (4464), the x64 behaviour, see real_to_int_narrows *)

(*@ case real_to_int_narrows  from: rusty lit/single/arithmetic/integer_overflow_with_real_cast.st (two's complement reading) *)
(*@ expect main.i = 4464 *)
(*@ expect main.j = 0 *)
PROGRAM main
VAR i, j : INT; END_VAR
i := REAL_TO_INT(70_000.4);
END_PROGRAM
