(* Standard functions with formal arguments, ABS, unsigned comparisons, arithmetic of bit
   strings: re-typed in reduced form from RuSTy's lit tests (tests/lit/single/builtin*). *)

(*@ case formal_arguments_of_standard_functions  from: rusty lit/single/builtin-named-arguments/main.st *)
(*@ expect main.r = [9, 4, 5, 13, 4, 2] *)
PROGRAM main
VAR x : DINT := 9; b : DINT := 3; c : DINT := 4; dividend : DINT := 20; divisor : DINT := 4;
    subtrahend : DINT := 7; r : ARRAY[1..6] OF DINT; END_VAR
r[1] := MOVE(IN := x);
r[2] := SEL(IN0 := b, IN1 := c, G := TRUE);
r[3] := DIV(IN2 := divisor, IN1 := dividend);
r[4] := SUB(IN2 := subtrahend, IN1 := dividend);
r[5] := SHL(N := 2, IN := 1);
r[6] := SHR(N := 1, IN := 4);
END_PROGRAM

(*@ case sizeof_and_bounds_of_a_variable_length_array  from: rusty lit/single/builtin-named-arguments/main.st (SIZEOF, UPPER_BOUND of ARRAY[*]) *)
(*@ na SIZEOF and ARRAY[*] with UPPER_BOUND/LOWER_BOUND: not supported here (README) *)

(*@ case bit_string_arithmetic  from: rusty lit/single/builtin/arithmetic_bit_strings.st *)
(*@ expect main.r = [256, 256, 255, 255, 255, 65536, 65536, 128, 128, 262, 262] *)
PROGRAM main
VAR b : BYTE := 16#FF; dw : DWORD := 16#100; di : DINT := 7; r : ARRAY[1..11] OF LINT; END_VAR
r[1] := ADD(b, 1); r[2] := b + 1;
r[3] := SUB(dw, 1); r[4] := dw - 1; r[5] := SUB(IN2 := 1, IN1 := dw);
r[6] := MUL(dw, dw); r[7] := dw * dw;
r[8] := DIV(dw, 2); r[9] := dw / 2;
r[10] := ADD(di, b); r[11] := di + b;
END_PROGRAM

(*@ case abs_of_signed_types  from: rusty lit/single/builtin/abs_signed.st *)
(*@ expect main.r = [120, 0, 121, 99, 98, 77, 0, 78, 88, 89, 1234567890123, -32768] *)
PROGRAM main
VAR m : INT := INT#-32768; r : ARRAY[1..12] OF LINT; END_VAR
r[1] := ABS(SINT#-120); r[2] := ABS(SINT#-0); r[3] := ABS(SINT#121);
r[4] := ABS(INT#-99); r[5] := ABS(INT#98);
r[6] := ABS(-77); r[7] := ABS(-0); r[8] := ABS(78);
r[9] := ABS(LINT#-88); r[10] := ABS(LINT#89); r[11] := ABS(LINT#-1234567890123);
r[12] := ABS(m);
END_PROGRAM

(*@ case comparison_functions_of_unsigned  from: rusty lit/single/builtin/compare_unsigned_arguments.st *)
(*@ expect main.r = [TRUE, TRUE, TRUE, TRUE] *)
PROGRAM main
VAR small : UDINT := 5; large : UDINT := 4000000000; r : ARRAY[1..4] OF BOOL; END_VAR
r[1] := GT(large, small); r[2] := LT(small, large); r[3] := GE(large, small); r[4] := LE(small, large);
END_PROGRAM
