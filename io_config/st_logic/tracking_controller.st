(* Tracking controller of the capsule robot in Structured Text: the same logic as
   function_blocks/tracking/controller.py (paper section 2.2, Eq. 17-18).

   Global magnet position (mm, robot frame) = EE(t_sample) + mount + offset, where the
   EE position passes a delay line of sensor_latency_cycles so that it pairs with the
   field sample of the same instant. Deadband with hysteresis: idle while the planar
   offset stays within deadband_mm; beyond it, re-target every cycle (ahead of the
   magnet by lead_time_s of its velocity), and stop only once the offset is below
   deadband_mm - hysteresis_mm and the magnet is slower than settle_speed_mm_s. While
   disabled the target follows the EE, so that enabling never moves the robot. *)
FUNCTION_BLOCK TrackingController
VAR_INPUT
    offset_x_mm : LREAL;        (* magnet in the array frame, mm *)
    offset_y_mm : LREAL;
    offset_z_mm : LREAL;
    estimate_ok : BOOL;         (* the estimator's pose is valid *)
    ee_x_mm : LREAL;            (* EE from FK of the drive feedback, mm *)
    ee_y_mm : LREAL;
    enable : BOOL;              (* track the magnet *)
    filtered_x_mm : LREAL;      (* optional: filtered global magnet (last cycle) *)
    filtered_y_mm : LREAL;
    filtered_vx_mm_s : LREAL;
    filtered_vy_mm_s : LREAL;
    filtered_valid : BOOL;      (* steer by the filtered position instead of the raw one *)
    {attribute 'parameter'}
    deadband_mm : LREAL := 3.0;
    {attribute 'parameter'}
    hysteresis_mm : LREAL := 1.5;
    {attribute 'parameter'}
    settle_speed_mm_s : LREAL := 5.0;
    {attribute 'parameter'}
    max_speed_mm_s : LREAL := 200.0;
    {attribute 'parameter'}
    lead_time_s : LREAL := 0.03;
    {attribute 'parameter'}
    velocity_filter_s : LREAL := 0.05;
    {attribute 'parameter'}
    sensor_latency_cycles : INT := 0;
    {attribute 'parameter'}
    mount_x_mm : LREAL := 0.0;  (* array centre relative to the EE centre *)
    {attribute 'parameter'}
    mount_y_mm : LREAL := 0.0;
    {attribute 'parameter'}
    mount_z_mm : LREAL := 0.0;
END_VAR
VAR_OUTPUT
    target_x_mm : LREAL;        (* EE target for the axis *)
    target_y_mm : LREAL;
    magnet_x_mm : LREAL;        (* global magnet *)
    magnet_y_mm : LREAL;
    magnet_z_mm : LREAL;
    magnet_vx_mm_s : LREAL;     (* estimated magnet velocity *)
    magnet_vy_mm_s : LREAL;
    tracking : BOOL;            (* re-targeting (beyond the deadband) *)
    offset_mm : LREAL;          (* planar norm of the offset *)
END_VAR
VAR CONSTANT
    MAX_DELAY : INT := 50;
END_VAR
VAR
    ring_x : ARRAY[0..MAX_DELAY] OF LREAL;  (* EE delay line *)
    ring_y : ARRAY[0..MAX_DELAY] OF LREAL;
    ring_index : INT;
    ring_primed : BOOL;
    delay : INT;
    paired_x, paired_y : LREAL;
    mag_x, mag_y, mag_z : LREAL;
    prev_x, prev_y : LREAL;
    vel_x, vel_y : LREAL;
    have_prev : BOOL;
    is_tracking : BOOL;
    primed : BOOL;
    ok : BOOL;
    dt, tau, alpha, speed, settle_mm, sum : LREAL;
    mx, my, vx, vy, dx, dy : LREAL;
    i : INT;
END_VAR

dt := TIME_TO_LREAL(PLC_CYCLE_TIME()) / 1000.0;

(* Delay line: the first push fills every slot. *)
delay := LIMIT(0, sensor_latency_cycles, MAX_DELAY);
IF NOT ring_primed THEN
    FOR i := 0 TO delay DO
        ring_x[i] := ee_x_mm;
        ring_y[i] := ee_y_mm;
    END_FOR
    ring_primed := TRUE;
END_IF
ring_x[ring_index] := ee_x_mm;
ring_y[ring_index] := ee_y_mm;
ring_index := (ring_index + 1) MOD (delay + 1);
paired_x := ring_x[ring_index];
paired_y := ring_y[ring_index];

IF NOT primed THEN
    target_x_mm := ee_x_mm;
    target_y_mm := ee_y_mm;
    primed := TRUE;
END_IF

sum := offset_x_mm + offset_y_mm + offset_z_mm;
ok := estimate_ok AND (sum - sum = 0.0);  (* FALSE for NaN and infinities *)
IF ok THEN
    offset_mm := SQRT(offset_x_mm * offset_x_mm + offset_y_mm * offset_y_mm);
    mag_x := paired_x + mount_x_mm + offset_x_mm;
    mag_y := paired_y + mount_y_mm + offset_y_mm;
    mag_z := mount_z_mm + offset_z_mm;
    IF NOT have_prev THEN
        prev_x := mag_x;
        prev_y := mag_y;
        vel_x := 0.0;
        vel_y := 0.0;
        have_prev := TRUE;
    ELSE
        (* First-order low-pass of the finite difference, exact discretisation. *)
        tau := velocity_filter_s;
        IF tau <= 0.0 THEN
            alpha := 1.0;
        ELSE
            alpha := 1.0 - EXP(-dt / tau);
        END_IF
        vel_x := vel_x + alpha * ((mag_x - prev_x) / dt - vel_x);
        vel_y := vel_y + alpha * ((mag_y - prev_y) / dt - vel_y);
        prev_x := mag_x;
        prev_y := mag_y;
        speed := SQRT(vel_x * vel_x + vel_y * vel_y);
        IF speed > max_speed_mm_s THEN
            vel_x := vel_x * (max_speed_mm_s / speed);
            vel_y := vel_y * (max_speed_mm_s / speed);
        END_IF
    END_IF
    magnet_x_mm := mag_x;
    magnet_y_mm := mag_y;
    magnet_z_mm := mag_z;
ELSE
    have_prev := FALSE;
    vel_x := 0.0;
    vel_y := 0.0;
END_IF
magnet_vx_mm_s := vel_x;
magnet_vy_mm_s := vel_y;

IF NOT enable THEN
    is_tracking := FALSE;
    target_x_mm := ee_x_mm;
    target_y_mm := ee_y_mm;
ELSIF NOT ok THEN
    is_tracking := FALSE;
ELSE
    IF filtered_valid THEN
        (* The filter's output is one cycle old: bring it to this cycle. *)
        mx := filtered_x_mm + dt * filtered_vx_mm_s;
        my := filtered_y_mm + dt * filtered_vy_mm_s;
        vx := filtered_vx_mm_s;
        vy := filtered_vy_mm_s;
        dx := mx - mount_x_mm - ee_x_mm;
        dy := my - mount_y_mm - ee_y_mm;
        offset_mm := SQRT(dx * dx + dy * dy);
    ELSE
        mx := mag_x;
        my := mag_y;
        vx := vel_x;
        vy := vel_y;
    END_IF
    speed := SQRT(vx * vx + vy * vy);
    IF NOT is_tracking THEN
        is_tracking := offset_mm > deadband_mm;
    ELSE
        settle_mm := MAX(deadband_mm - hysteresis_mm, 0.0);
        IF offset_mm < settle_mm AND speed < settle_speed_mm_s THEN
            is_tracking := FALSE;
        END_IF
    END_IF
    IF is_tracking THEN
        target_x_mm := mx - mount_x_mm + lead_time_s * vx;
        target_y_mm := my - mount_y_mm + lead_time_s * vy;
    END_IF
END_IF
tracking := is_tracking;
END_FUNCTION_BLOCK
