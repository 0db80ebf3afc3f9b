(* Control flow, re-typed in reduced form from RuSTy's tests/correctness/control_flow.rs. *)

(*@ case if_else_branch  from: rusty control_flow.rs adding_through_conditions *)
(*@ expect main = 100 *)
FUNCTION main : DINT
VAR inc : DINT; cond : BOOL; END_VAR
cond := FALSE;
IF cond THEN inc := inc + 10; ELSE inc := inc + 100; END_IF
main := inc;
END_FUNCTION

(*@ case result_read_in_the_body  from: rusty control_flow.rs adding_through_conditions_to_function_return *)
(*@ expect main = 10 *)
FUNCTION main : DINT
main := 0;
IF TRUE THEN main := main + 10; ELSE main := main + 100; END_IF
END_FUNCTION

(*@ case early_return  from: rusty control_flow.rs early_return_test *)
(*@ expect main = 100 *)
FUNCTION main : DINT
main := 100;
RETURN;
main := 200;
END_FUNCTION

(*@ case for_over_the_result_with_continue  from: rusty control_flow.rs for_continue_test *)
(*@ expect main = 11 *)
FUNCTION main : DINT
FOR main := 1 TO 10 BY 1 DO
    main := 10;
    CONTINUE;
    main := 200;
END_FOR
END_FUNCTION

(*@ case while_with_continue  from: rusty control_flow.rs while_continue_test *)
(*@ expect main = 10 *)
FUNCTION main : DINT
main := 1;
WHILE main < 10 DO
    main := main + 1;
    CONTINUE;
    main := 200;
END_WHILE
END_FUNCTION

(*@ case exits_keep_the_value  from: rusty control_flow.rs loop_exit_test *)
(*@ expect main = 100 *)
FUNCTION main : DINT
FOR main := 100 TO 1000 BY 7 DO
    EXIT;
    main := 200;
END_FOR
WHILE main > 50 DO
    EXIT;
    main := 200;
END_WHILE
END_FUNCTION

(*@ case for_up_and_down  from: rusty control_flow.rs for_loop_and_decrement_10_times *)
(*@ expect main = 120 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 100;
FOR i := 1 TO 10 DO main := main + 1; END_FOR
FOR i := 10 TO 1 BY -1 DO main := main + 1; END_FOR
END_FUNCTION

(*@ case for_end_changed_in_the_body  from: rusty control_flow.rs for_loop_and_increment_10_times_change_vars *)
(*@ expect main = 110 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
VAR_TEMP first, last : INT; END_VAR
main := 100;
first := 1;
last := 2;
FOR i := first TO last BY 1 DO
    main := main + 1;
    last := 10;
END_FOR
END_FUNCTION

(*@ case for_negative_step_past_the_end  from: rusty control_flow.rs for_loop_overflow *)
(*@ expect main.ret = 101 *)
(*@ expect main.i = -1 *)
PROGRAM main
VAR i : INT; ret : DINT; END_VAR
ret := 100;
FOR i := 1 TO 0 BY -2 DO ret := ret + 1; END_FOR
END_PROGRAM

(*@ case hex_all_ones_in_signed_types  from: rusty control_flow.rs for_loop_variable_does_not_affect_other_variables_int *)
(*@ expect main.a = -1 *)
(*@ expect main.b = -1 *)
(*@ expect main.c = -1 *)
(*@ expect main.d = -1 *)
(*@ expect main.ret = 110 *)
PROGRAM main
VAR a : SINT; b : INT; c : DINT; d : LINT; i : INT; ret : DINT; END_VAR
a := 16#FF;
b := 16#FFFF;
c := 16#FFFF_FFFF;
d := 16#FFFF_FFFF_FFFF_FFFF;
ret := 100;
FOR i := 1 TO 10 DO ret := ret + 1; END_FOR
END_PROGRAM

(*@ case for_by_two  from: rusty control_flow.rs for_loop_and_increment_10_times_skipping_1 *)
(*@ expect main = 1005 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 1000;
FOR i := 1 TO 10 BY 2 DO main := main + 1; END_FOR
END_FUNCTION

(*@ case while_not_entered  from: rusty control_flow.rs while_loop_no_entry *)
(*@ expect main = 5 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 5;
i := 0;
WHILE i < 0 DO i := i + 1; main := main + 10; END_WHILE
main := main + (i * 1000);
END_FUNCTION

(*@ case exit_from_if_in_while  from: rusty control_flow.rs exit_in_if_in_while_loop *)
(*@ expect main = 10 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
WHILE i < 20 DO
    i := i + 1;
    IF i >= 10 THEN EXIT; END_IF
END_WHILE
main := i;
END_FUNCTION

(*@ case exit_inner_for_only  from: rusty control_flow.rs exit_in_for_loop_in_while_loop *)
(*@ expect main = 20 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 0;
WHILE main < 20 DO
    main := main + 1;
    FOR i := 0 TO 10 BY 1 DO EXIT; END_FOR
END_WHILE
main := i + main;
END_FUNCTION

(*@ case continue_inner_for  from: rusty control_flow.rs continue_in_for_loop_in_while_loop *)
(*@ expect main = 31 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 0;
WHILE main < 20 DO
    main := main + 1;
    FOR i := 0 TO 10 BY 1 DO CONTINUE; main := 200; END_FOR
END_WHILE
main := i + main;
END_FUNCTION

(*@ case repeat_runs_once  from: rusty control_flow.rs repeat_loop_no_entry *)
(*@ expect main = 1017 *)
FUNCTION main : DINT
VAR i : INT; END_VAR
main := 7;
REPEAT i := i + 1; main := main + 10; UNTIL i > 0 END_REPEAT
main := main + (i * 1000);
END_FUNCTION

(*@ case while_ten_times  from: rusty control_flow.rs while_loop_10_times *)
(*@ expect main = 10101 *)
FUNCTION main : DINT
VAR i : DINT; END_VAR
main := 1;
WHILE i < 10 DO i := i + 1; main := main + 10; END_WHILE
main := main + (i * 1000);
END_FUNCTION

(*@ case repeat_until_a_variable  from: rusty control_flow.rs repeat_loop_reference *)
(*@ expect main = 11111 *)
FUNCTION main : DINT
VAR i : DINT; b : BOOL; END_VAR
main := 1;
REPEAT i := i + 1; main := main + 10; b := i > 10; UNTIL b END_REPEAT
main := main + (i * 1000);
END_FUNCTION

(*@ case case_lists_and_ranges  from: rusty control_flow.rs case_statement *)
(*@ expect main.r = [101, 101, 201, 201, 301, 301, 7, 1] *)
PROGRAM main
VAR r : ARRAY[1..8] OF INT; k : INT; sel : ARRAY[1..8] OF INT := [1, 9, 10, 19, 20, 29, 999, 0]; END_VAR
FOR k := 1 TO 8 DO
    r[k] := 1;
    CASE sel[k] OF
        1, 2, 3, 4, 5, 6, 7, 8, 9: r[k] := 101;
        10, 11, 12..19: r[k] := 201;
        20..24, 25..29: r[k] := 301;
        100..998: r[k] := 2;
    ELSE
        IF sel[k] > 0 THEN r[k] := 7; END_IF
    END_CASE
END_FOR
END_PROGRAM
