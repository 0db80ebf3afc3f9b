(* The winch demo's sequence (io_config/winch_demo.yaml): every winch is powered, homed
   by set position, then moved through MC_MoveAbsolute, MC_MoveRelative, MC_MoveVelocity
   (positive), MC_Halt, MC_MoveVelocity (negative, half the speed) and MC_Stop. Positions in mm,
   velocities in mm/s, as the axes: section scales them. *)

VAR_GLOBAL
    winch1 : AXIS_REF := (AxisName := 'winch1');
    winch2 : AXIS_REF := (AxisName := 'winch2');
    winch3 : AXIS_REF := (AxisName := 'winch3');
END_VAR

(* One winch's sequence. step: 0 waiting for power and start, 10 homing, 20 absolute
   move, 30 relative move, 40 velocity up, 50 halt, 60 velocity down, 70 stop held,
   80 stop released, 100 done; 999 an error (error_id the failing block's ErrorID).
   others_failed (another axis in ErrorStop) stops a running sequence with MC_Stop at
   the axis's own deceleration: step 90, then 95 stopped (held in Stopping).
   The odd steps 25, 35, 55, 75 dwell settle_time at rest and then record the actual
   position in at_absolute, at_relative, at_halt, at_stop. *)
FUNCTION_BLOCK FB_WinchSequence
VAR_IN_OUT
    Axis : AXIS_REF;
END_VAR
VAR_INPUT
    start : BOOL;
    others_failed : BOOL;        (* another axis is in ErrorStop: stop this one *)
    home_position : LREAL;       (* mm *)
    absolute_target : LREAL;     (* mm *)
    relative_distance : LREAL;   (* mm *)
    move_velocity : LREAL;       (* mm/s, of the absolute and relative moves *)
    run_velocity : LREAL;        (* mm/s, of the velocity move up; down at half of it *)
    cruise_time : TIME;          (* at run_velocity before the halt and the stop *)
    settle_time : TIME;          (* at rest before a position is recorded *)
END_VAR
VAR_OUTPUT
    step : INT;
    done : BOOL;
    error : BOOL;
    error_id : WORD;
    stopped : BOOL;              (* stopped because another axis failed *)
    state : INT;                 (* MC_ReadStatus.State: 0 Disabled .. 6 ErrorStop *)
    position : LREAL;            (* mm *)
    velocity : LREAL;            (* mm/s *)
    at_absolute : LREAL;
    at_relative : LREAL;
    at_halt : LREAL;
    at_stop : LREAL;
END_VAR
VAR
    power : MC_Power;
    home : MC_Home;
    absolute : MC_MoveAbsolute;
    relative : MC_MoveRelative;
    run_up : MC_MoveVelocity;
    halt : MC_Halt;
    run_down : MC_MoveVelocity;
    stop : MC_Stop;
    status : MC_ReadStatus;
    where : MC_ReadActualPosition;
    speed : MC_ReadActualVelocity;
    cruise : TON;
    settle : TON;
END_VAR
power(Axis := Axis, Enable := TRUE);
status(Axis := Axis, Enable := TRUE);
where(Axis := Axis, Enable := TRUE);
speed(Axis := Axis, Enable := TRUE);

home(Axis := Axis, Execute := step = 10, Position := home_position);
absolute(Axis := Axis, Execute := step = 20, Position := absolute_target,
         Velocity := move_velocity);
relative(Axis := Axis, Execute := step = 30, Distance := relative_distance,
         Velocity := move_velocity);
run_up(Axis := Axis, Execute := step = 40, Velocity := run_velocity, Direction := 1);
halt(Axis := Axis, Execute := step = 50);
run_down(Axis := Axis, Execute := step = 60, Velocity := 0.5 * run_velocity,
         Direction := 3);
IF others_failed AND step >= 10 AND step <= 60 THEN
    step := 90;
END_IF;
stop(Axis := Axis, Execute := step = 70 OR step >= 90 AND step <= 95);
cruise(IN := (step = 40 AND run_up.InVelocity) OR (step = 60 AND run_down.InVelocity),
       PT := cruise_time);
settle(IN := step = 25 OR step = 35 OR step = 55 OR step = 75, PT := settle_time);

CASE step OF
    0:
        IF start AND power.Status AND status.Standstill THEN
            step := 10;
        END_IF;
    10:
        IF home.Done THEN
            step := 20;
        END_IF;
    20:
        IF absolute.Done THEN
            step := 25;
        END_IF;
    25:
        IF settle.Q THEN
            at_absolute := where.Position;
            step := 30;
        END_IF;
    30:
        IF relative.Done THEN
            step := 35;
        END_IF;
    35:
        IF settle.Q THEN
            at_relative := where.Position;
            step := 40;
        END_IF;
    40:
        IF cruise.Q THEN
            step := 50;
        END_IF;
    50:
        IF halt.Done THEN
            step := 55;
        END_IF;
    55:
        IF settle.Q THEN
            at_halt := where.Position;
            step := 60;
        END_IF;
    60:
        IF cruise.Q THEN
            step := 70;
        END_IF;
    70:
        IF stop.Done THEN
            step := 75;
        END_IF;
    75:
        (* MC_Stop.Execute is FALSE from here: the axis leaves Stopping. *)
        IF settle.Q THEN
            at_stop := where.Position;
            step := 80;
        END_IF;
    80:
        IF status.Standstill THEN
            step := 100;
        END_IF;
    90:
        IF stop.Done THEN
            step := 95;
        END_IF;
END_CASE;

IF power.Error THEN
    error_id := power.ErrorID;
ELSIF home.Error THEN
    error_id := home.ErrorID;
ELSIF absolute.Error THEN
    error_id := absolute.ErrorID;
ELSIF relative.Error THEN
    error_id := relative.ErrorID;
ELSIF run_up.Error THEN
    error_id := run_up.ErrorID;
ELSIF halt.Error THEN
    error_id := halt.ErrorID;
ELSIF run_down.Error THEN
    error_id := run_down.ErrorID;
ELSIF stop.Error THEN
    error_id := stop.ErrorID;
END_IF;
IF error_id <> 0 AND step <> 999 THEN
    step := 999;
END_IF;
error := step = 999;
done := step = 100;
stopped := step = 95;
state := status.State;
position := where.Position;
velocity := speed.Velocity;
END_FUNCTION_BLOCK

(* The three winches, each through its own sequence; the outputs show each one's
   step, PLCopen state, position and the positions recorded at rest. *)
PROGRAM WINCH_DEMO
VAR_INPUT
    start : BOOL;
END_VAR
VAR_OUTPUT
    done : BOOL;
    error : BOOL;
    stopped : BOOL;              (* an axis failed; every other one stopped *)
    w1_step : INT;
    w1_state : INT;
    w1_position : LREAL;
    w1_at_absolute : LREAL;
    w1_at_relative : LREAL;
    w1_at_halt : LREAL;
    w1_at_stop : LREAL;
    w2_step : INT;
    w2_state : INT;
    w2_position : LREAL;
    w2_at_absolute : LREAL;
    w2_at_relative : LREAL;
    w2_at_halt : LREAL;
    w2_at_stop : LREAL;
    w3_step : INT;
    w3_state : INT;
    w3_position : LREAL;
    w3_at_absolute : LREAL;
    w3_at_relative : LREAL;
    w3_at_halt : LREAL;
    w3_at_stop : LREAL;
END_VAR
VAR
    seq1 : FB_WinchSequence;
    seq2 : FB_WinchSequence;
    seq3 : FB_WinchSequence;
    status1 : MC_ReadStatus;
    status2 : MC_ReadStatus;
    status3 : MC_ReadStatus;
    failed1 : BOOL;
    failed2 : BOOL;
    failed3 : BOOL;
END_VAR
(* Which axes are in ErrorStop, before any sequence runs: the others stop in this same
   cycle. *)
status1(Axis := winch1, Enable := TRUE, ErrorStop => failed1);
status2(Axis := winch2, Enable := TRUE, ErrorStop => failed2);
status3(Axis := winch3, Enable := TRUE, ErrorStop => failed3);
seq1(Axis := winch1, start := start, others_failed := failed2 OR failed3,
     home_position := 100.0, absolute_target := 400.0,
     relative_distance := -150.0, move_velocity := 200.0, run_velocity := 100.0,
     cruise_time := T#500ms, settle_time := T#100ms,
     step => w1_step, state => w1_state, position => w1_position,
     at_absolute => w1_at_absolute, at_relative => w1_at_relative,
     at_halt => w1_at_halt, at_stop => w1_at_stop);
seq2(Axis := winch2, start := start, others_failed := failed1 OR failed3,
     home_position := 50.0, absolute_target := 250.0,
     relative_distance := 80.0, move_velocity := 150.0, run_velocity := 60.0,
     cruise_time := T#500ms, settle_time := T#100ms,
     step => w2_step, state => w2_state, position => w2_position,
     at_absolute => w2_at_absolute, at_relative => w2_at_relative,
     at_halt => w2_at_halt, at_stop => w2_at_stop);
seq3(Axis := winch3, start := start, others_failed := failed1 OR failed2,
     home_position := 0.0, absolute_target := 120.0,
     relative_distance := 30.0, move_velocity := 100.0, run_velocity := 40.0,
     cruise_time := T#500ms, settle_time := T#100ms,
     step => w3_step, state => w3_state, position => w3_position,
     at_absolute => w3_at_absolute, at_relative => w3_at_relative,
     at_halt => w3_at_halt, at_stop => w3_at_stop);
done := seq1.done AND seq2.done AND seq3.done;
error := seq1.error OR seq2.error OR seq3.error;
stopped := error AND (seq1.error OR seq1.stopped) AND (seq2.error OR seq2.stopped)
           AND (seq3.error OR seq3.stopped);
END_PROGRAM
