(* FOR over unsigned counters and CASE over unsigned selectors: re-typed in reduced form
   from RuSTy's lit tests (tests/lit/single/control_statements/). *)

(*@ case for_to_count_minus_one_of_zero  from: rusty lit/single/control_statements/for_unsigned_counter/udint_end_from_subtraction.st *)
(*@ expect main.passes = 0 *)
PROGRAM main
VAR i : UDINT; count : UDINT := 0; passes : DINT; END_VAR
FOR i := 0 TO count - 1 DO
    passes := passes + 1;
    IF passes >= 3 THEN EXIT; END_IF
END_FOR
END_PROGRAM

(*@ case udint_counting_down_through_the_midpoint  from: rusty lit/single/control_statements/for_unsigned_counter/udint_counter_counting_down.st *)
(*@ expect main.seen = [2147483649, 2147483648, 2147483647, 2147483646, 0] *)
PROGRAM main
VAR i : UDINT; seen : ARRAY[1..5] OF UDINT; n : INT; END_VAR
FOR i := 16#8000_0001 TO 16#7FFF_FFFE BY -1 DO
    n := n + 1;
    IF n <= 5 THEN seen[n] := i; END_IF
END_FOR
END_PROGRAM

(*@ case udint_step_variable_through_the_midpoint  from: rusty lit/single/control_statements/for_unsigned_counter/udint_step_from_variable.st *)
(*@ expect main.seen = [2147483646, 2147483648, 2147483650, 0] *)
PROGRAM main
VAR i : UDINT; first : UDINT := 16#7FFF_FFFE; last : UDINT := 16#8000_0002; step : UDINT := 2;
    seen : ARRAY[1..4] OF UDINT; n : INT; END_VAR
FOR i := first TO last BY step DO
    n := n + 1;
    IF n <= 4 THEN seen[n] := i; END_IF
END_FOR
END_PROGRAM

(*@ case byte_case_range_around_the_midpoint  from: rusty lit/single/control_statements/case_unsigned_selector/byte_range_around_midpoint.st *)
(*@ expect main.r = [0, 1, 1, 1, 0] *)
FUNCTION classify : DINT
VAR_INPUT x : BYTE; END_VAR
CASE x OF
    127..129: classify := 1;
ELSE
    classify := 0;
END_CASE
END_FUNCTION
PROGRAM main
VAR r : ARRAY[1..5] OF DINT; END_VAR
r[1] := classify(126); r[2] := classify(127); r[3] := classify(128);
r[4] := classify(129); r[5] := classify(130);
END_PROGRAM
