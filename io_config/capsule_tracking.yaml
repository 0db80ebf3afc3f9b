# The capsule tracking machine (Kim et al. 2020) on the simulated machine.
#
# One 10 ms task: Hall ADC counts (Modbus) -> field in mT -> low-pass -> LM pose of the
# magnet in the array frame -> CDPR motion axis (FK of the drive feedback, profiled
# targets) -> tracking controller (deadband, global magnet = FK(EE) + pose) -> four
# CiA 402 winch drives (CANopen, CSP). The `simulation:` section starts, in-process, the
# simulated drives on python-can's virtual bus, the simulated Modbus module on
# 127.0.0.1 and the physics twin (magpylib field, standard error model).
#
# For real hardware use capsule_tracking_hw.yaml (same logic, no simulation section).
project:
  name: capsule-tracking
  description: Robotic localization of a magnetic capsule with a planar cable robot

plc:
  base_tick_ms: 1
  watchdog_reaction: safe_state
  snapshot_interval_ms: 50
  # What an operator tunes from the HMI survives a stop, a kill and a power cut (real
  # clock only: a --virtual-time run is a reproducible experiment on a fresh machine).
  # `plc retain show|clear io_config/capsule_tracking.yaml` shows or forgets it.
  retain:
    file: ~/.local/state/capsule-plc/capsule_tracking.retain
    interval_ms: 1000
    parameters: [tracker.deadband_mm, tracker.hysteresis_mm, lowpass.cutoff_hz,
                 axis.max_speed_mm_s, axis.home_x_mm, axis.home_y_mm]

tasks:
  capsule:
    interval_ms: 10
    priority: 1
    # Chosen from measured cost with a margin for a machine twice as slow (README,
    # "Timing defaults"): an overrun is a cycle longer than its 10 ms interval; the
    # watchdog trips after 5 in a row or on one cycle longer than 50 ms (a hung
    # program), far beyond the slowest cycle measured on a slow, busy machine.
    watchdog_ms: 10
    watchdog_sensitivity: 5
    # Compliance budgets for `plc check-cycle` (simulated devices in-process): twice
    # the exec p50 / p99 measured on the development machine.
    budgets: {exec_p50_ms: 4.0, exec_p99_ms: 8.0, lateness_p99_ms: 3.0, overruns: 0}
    blocks: [adc_field, lowpass, pose, axis, tracker, magnet_filter]
  # What the operator looks at, computed ten times a second off the fast cycle.
  display:
    interval_ms: 100
    priority: 20
    watchdog_ms: 50
    blocks: [fitted_field]

devices:
  adc:
    driver: modbus_ai
    transport: tcp
    host: 127.0.0.1
    port: 5020
    device_id: 1
    timeout_ms: 8
    retries: 0
    read_mode: prefetch
    # One late answer marks the inputs STALE (the blocks hold their last values); no
    # good answer for 10 cycles makes them BAD and puts the machine in its safe state.
    stale_after_ms: 100
    registers:
      function: input
      start_address: 0
      channels: 25
      data_type: int16
      scale: 0.0012207403790398877   # 40 mT / 32767 counts
      unit: mT
  drives:
    driver: canopen
    interface: virtual
    channel: capsule_can0
    bitrate: 1000000
    sync_period_ms: 10
    heartbeat_consumer_ms: 30
    tpdo_timeout_cycles: 2
    drives:
      winch1: {node_id: 1, eds: eds/winch_drive.eds, heartbeat_ms: 10}
      winch2: {node_id: 2, eds: eds/winch_drive.eds, heartbeat_ms: 10}
      winch3: {node_id: 3, eds: eds/winch_drive.eds, heartbeat_ms: 10}
      winch4: {node_id: 4, eds: eds/winch_drive.eds, heartbeat_ms: 10}

variables:
  sensors.bz_raw_mT:  {type: "ARRAY[0..24] OF LREAL", unit: mT, description: "calibrated field, baseline removed"}
  sensors.valid:      {type: "ARRAY[0..24] OF BOOL", description: channel usable}
  sensors.bz_mT:      {type: "ARRAY[0..24] OF LREAL", unit: mT, description: low-passed field}
  sensors.fitted_mT:  {type: "ARRAY[0..24] OF LREAL", unit: mT, description: field of the estimated pose}
  sensors.bad_channels: {type: INT}
  sensors.ok:         {type: BOOL}
  sensors.calibrated: {type: BOOL, description: "a Hall calibration (plc calibrate) is applied"}
  sensors.calibration: {type: STRING, description: "calibration file in use and when it was made"}
  sensors.calibration_age_s: {type: LREAL, unit: s, description: "age of the calibration, -1 unknown"}
  pose.x_mm:          {type: LREAL, unit: mm, description: magnet in the array frame}
  pose.y_mm:          {type: LREAL, unit: mm}
  pose.z_mm:          {type: LREAL, unit: mm}
  pose.theta_deg:     {type: LREAL, unit: deg}
  pose.phi_deg:       {type: LREAL, unit: deg}
  pose.residual_mT:   {type: LREAL, unit: mT}
  pose.iterations:    {type: INT}
  pose.status:        {type: INT, description: "0 OK, 1 not converged, 2 lost"}
  pose.ok:            {type: BOOL}
  pose.sigma_x_mm:    {type: LREAL, unit: mm}
  pose.sigma_y_mm:    {type: LREAL, unit: mm}
  pose.sigma_z_mm:    {type: LREAL, unit: mm}
  axis.ee_x_mm:       {type: LREAL, unit: mm, description: EE from drive feedback (FK)}
  axis.ee_y_mm:       {type: LREAL, unit: mm}
  axis.cmd_x_mm:      {type: LREAL, unit: mm}
  axis.cmd_y_mm:      {type: LREAL, unit: mm}
  axis.cable_length_mm: {type: "ARRAY[0..3] OF LREAL", unit: mm}
  axis.state:         {type: INT, description: "AxisState: 0 disabled .. 5 error"}
  axis.following_error_mm: {type: LREAL, unit: mm}
  axis.in_position:   {type: BOOL}
  axis.error:         {type: BOOL}
  tracking.target_x_mm: {type: LREAL, unit: mm}
  tracking.target_y_mm: {type: LREAL, unit: mm}
  tracking.magnet_x_mm: {type: LREAL, unit: mm, description: global magnet = FK(EE) + pose}
  tracking.magnet_y_mm: {type: LREAL, unit: mm}
  tracking.magnet_z_mm: {type: LREAL, unit: mm}
  tracking.active:    {type: BOOL}
  tracking.offset_mm: {type: LREAL, unit: mm}
  magnet.x_mm:        {type: LREAL, unit: mm, description: "global magnet, Kalman-filtered"}
  magnet.y_mm:        {type: LREAL, unit: mm}
  magnet.z_mm:        {type: LREAL, unit: mm}
  magnet.vx_mm_s:     {type: LREAL, unit: mm/s}
  magnet.vy_mm_s:     {type: LREAL, unit: mm/s}
  magnet.sigma_xy_mm: {type: LREAL, unit: mm}
  magnet.valid:       {type: BOOL}
  magnet.theta_deg:   {type: LREAL, unit: deg, description: filtered axis polar angle}
  magnet.phi_deg:     {type: LREAL, unit: deg}
  cmd.enable:         {type: BOOL, initial: true, writable: true, description: enable the robot}
  cmd.tracking:       {type: BOOL, initial: true, writable: true, description: follow the magnet}
  cmd.home:           {type: BOOL, writable: true, description: rising edge sets home}
  cmd.quick_stop:     {type: BOOL, writable: true}
  cmd.capture_baseline: {type: BOOL, writable: true, description: "rising edge: baseline (no magnet)"}
  cmd.reset_track:    {type: BOOL, writable: true, description: "rising edge: cold-start the estimator"}
  sim.true_x_mm:      {type: LREAL, unit: mm, description: true magnet (simulation only)}
  sim.true_y_mm:      {type: LREAL, unit: mm}
  sim.true_z_mm:      {type: LREAL, unit: mm}
  sim.true_ee_x_mm:   {type: LREAL, unit: mm}
  sim.true_ee_y_mm:   {type: LREAL, unit: mm}

blocks:
  adc_field:
    type: function_blocks.acquisition.adc:AdcToField
    params: {full_scale_mT: 40.0, full_scale_counts: 32767, max_bad_channels: 3}
    inputs: {counts: adc.counts, capture_baseline: cmd.capture_baseline}
    outputs: {field_mT: sensors.bz_raw_mT, valid: sensors.valid,
              bad_channels: sensors.bad_channels, ok: sensors.ok,
              calibration_active: sensors.calibrated, calibration_info: sensors.calibration,
              calibration_age_s: sensors.calibration_age_s}
  lowpass:
    type: function_blocks.filters.lowpass:LowPass
    params: {kind: butterworth, order: 2, cutoff_hz: 15.0}
    inputs: {x: sensors.bz_raw_mT, valid: sensors.valid}
    outputs: {y: sensors.bz_mT}
  pose:
    type: function_blocks.magnetics.lm_block:LmPoseEstimator
    params: {model: cylinder, remanence_T: 1.32, diameter_mm: 20.0, height_mm: 10.0,
             pitch_mm: 8.0, rows: 5, cols: 5, max_iterations: 10, noise_mT: 0.01}
    inputs: {field_mT: sensors.bz_mT, valid: sensors.valid, reset_track: cmd.reset_track}
    outputs: {x_mm: pose.x_mm, y_mm: pose.y_mm, z_mm: pose.z_mm, theta_deg: pose.theta_deg,
              phi_deg: pose.phi_deg, residual_mT: pose.residual_mT,
              iterations: pose.iterations, status: pose.status, ok: pose.ok,
              sigma_x_mm: pose.sigma_x_mm, sigma_y_mm: pose.sigma_y_mm,
              sigma_z_mm: pose.sigma_z_mm}
  # The axis runs before the tracker so that the tracker pairs this cycle's pose with
  # this cycle's EE feedback (both describe the same instant).
  axis:
    type: function_blocks.cdpr.motion_axis:CdprMotionAxis
    params:
      anchors_mm: [[-400.0, -400.0], [400.0, -400.0], [400.0, 400.0], [-400.0, 400.0]]
      attachments_mm: [[-18.5, -18.5], [18.5, -18.5], [18.5, 18.5], [-18.5, 18.5]]
      drum_radius_mm: 20.0
      gear_ratio: 10.0
      counts_per_turn: 4096
      max_speed_mm_s: 150.0
      max_accel_mm_s2: 1500.0
      following_error_limit_mm: 5.0
    inputs:
      position_actual: [drives.winch1.position_actual, drives.winch2.position_actual,
                        drives.winch3.position_actual, drives.winch4.position_actual]
      operation_enabled: [drives.winch1.operation_enabled, drives.winch2.operation_enabled,
                          drives.winch3.operation_enabled, drives.winch4.operation_enabled]
      drive_fault: [drives.winch1.fault, drives.winch2.fault, drives.winch3.fault,
                    drives.winch4.fault]
      target_x_mm: tracking.target_x_mm
      target_y_mm: tracking.target_y_mm
      enable: cmd.enable
      home: cmd.home
      quick_stop: cmd.quick_stop
    outputs:
      drive_enable: [drives.winch1.enable, drives.winch2.enable, drives.winch3.enable,
                     drives.winch4.enable]
      target_position: [drives.winch1.target_position, drives.winch2.target_position,
                        drives.winch3.target_position, drives.winch4.target_position]
      ee_x_mm: axis.ee_x_mm
      ee_y_mm: axis.ee_y_mm
      cmd_x_mm: axis.cmd_x_mm
      cmd_y_mm: axis.cmd_y_mm
      cable_length_mm: axis.cable_length_mm
      state: axis.state
      following_error_mm: axis.following_error_mm
      in_position: axis.in_position
      error: axis.error
  tracker:
    type: function_blocks.tracking.controller:TrackingController
    # The Modbus module is read by prefetch: its sample is one cycle older than the
    # drive feedback latched with it, so the tracker pairs it with last cycle's EE.
    params: {deadband_mm: 3.0, hysteresis_mm: 1.5, lead_time_s: 0.03, sensor_latency_cycles: 1}
    inputs: {offset_x_mm: pose.x_mm, offset_y_mm: pose.y_mm, offset_z_mm: pose.z_mm,
             estimate_ok: pose.ok, ee_x_mm: axis.ee_x_mm, ee_y_mm: axis.ee_y_mm,
             enable: cmd.tracking, filtered_x_mm: magnet.x_mm, filtered_y_mm: magnet.y_mm,
             filtered_vx_mm_s: magnet.vx_mm_s, filtered_vy_mm_s: magnet.vy_mm_s,
             filtered_valid: magnet.valid}
    outputs: {target_x_mm: tracking.target_x_mm, target_y_mm: tracking.target_y_mm,
              magnet_x_mm: tracking.magnet_x_mm, magnet_y_mm: tracking.magnet_y_mm,
              magnet_z_mm: tracking.magnet_z_mm, tracking: tracking.active,
              offset_mm: tracking.offset_mm}
  # The reported capsule position: the global estimate weighed by the pose's own
  # uncertainty (millimetres at 80 mm above the array, tenths at 40 mm).
  magnet_filter:
    type: function_blocks.tracking.kalman:MagnetKalman
    params: {accel_noise_mm_s2: 20.0, extra_sigma_mm: 0.2, axis_sigma_deg: 1.0,
             axis_accel_noise_deg_s2: 10.0}
    inputs: {x_mm: tracking.magnet_x_mm, y_mm: tracking.magnet_y_mm, z_mm: tracking.magnet_z_mm,
             sigma_x_mm: pose.sigma_x_mm, sigma_y_mm: pose.sigma_y_mm,
             sigma_z_mm: pose.sigma_z_mm, ok: pose.ok, theta_deg: pose.theta_deg,
             phi_deg: pose.phi_deg}
    outputs: {fx_mm: magnet.x_mm, fy_mm: magnet.y_mm, fz_mm: magnet.z_mm,
              ftheta_deg: magnet.theta_deg, fphi_deg: magnet.phi_deg,
              vx_mm_s: magnet.vx_mm_s, vy_mm_s: magnet.vy_mm_s,
              fsigma_xy_mm: magnet.sigma_xy_mm, valid: magnet.valid}

  fitted_field:
    type: function_blocks.magnetics.fitted_field:FittedField
    params: {model: cylinder, remanence_T: 1.32, diameter_mm: 20.0, height_mm: 10.0,
             pitch_mm: 8.0, rows: 5, cols: 5}
    inputs: {x_mm: pose.x_mm, y_mm: pose.y_mm, z_mm: pose.z_mm, theta_deg: pose.theta_deg,
             phi_deg: pose.phi_deg, ok: pose.ok}
    outputs: {fitted_mT: sensors.fitted_mT}

trace:
  variables: [sim.true_x_mm, sim.true_y_mm, sim.true_z_mm, tracking.magnet_x_mm,
              tracking.magnet_y_mm, tracking.magnet_z_mm, magnet.x_mm, magnet.y_mm,
              pose.x_mm, pose.y_mm, pose.z_mm,
              pose.theta_deg, pose.phi_deg, pose.status, axis.ee_x_mm, axis.ee_y_mm,
              sim.true_ee_x_mm, sim.true_ee_y_mm, axis.cable_length_mm,
              drives.winch1.position_actual, drives.winch2.position_actual,
              drives.winch3.position_actual, drives.winch4.position_actual]

hmi:
  title: Capsule tracking
  tracking:
    anchors_mm: [[-400, -400], [400, -400], [400, 400], [-400, 400]]
    ee_size_mm: 37
    ee_x: axis.ee_x_mm
    ee_y: axis.ee_y_mm
    magnet_x: magnet.x_mm
    magnet_y: magnet.y_mm
    true_x: sim.true_x_mm
    true_y: sim.true_y_mm
  sensors: {field: sensors.bz_mT, fitted: sensors.fitted_mT, rows: 5, cols: 5, pitch_mm: 8}
  trends: [pose.x_mm, pose.y_mm, pose.z_mm, tracking.offset_mm, pose.residual_mT]
  parameters: [tracker.deadband_mm, tracker.hysteresis_mm, lowpass.cutoff_hz,
               axis.max_speed_mm_s]

simulation:
  enabled: true
  # What the magnet does when the command line names no --scenario: the paper's
  # intestine path, played forward and back in a loop (`loop: false` plays it once),
  # so that the first run shows the robot tracking. `--scenario static` keeps the
  # magnet still; `--scenario NAME` plays an experiment once and ends with it.
  scenario: intestine
  seed: 1
  magnet: {diameter_mm: 20.0, height_mm: 10.0, remanence_T: 1.32}
  error_model: {name: standard}
  adc_device: adc
  drive_devices: [drives]
  axis_block: axis
  estimator_block: pose
  tracking_block: tracker
  # What the report scores as the global capsule position.
  global_estimate: [magnet.x_mm, magnet.y_mm, magnet.z_mm]
  # ... and as the capsule's orientation.
  orientation_estimate: [magnet.theta_deg, magnet.phi_deg]
