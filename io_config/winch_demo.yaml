# Three winches moved with the PLCopen Motion Control blocks from Structured Text
# (README "Moving an axis"):
#
# - winch1 and winch2: CiA 402 drives on CANopen (eds/winch_drive.eds), cyclic
#   synchronous position, 1000 counts per mm of cable;
# - winch3: a CiA 402 drive on Modbus TCP (register map generic_cia402), csp, 512
#   counts per mm.
#
# The ST program (winch_logic/winch_sequence.st) powers each axis, homes it (winch1
# and winch2 by the drive's own homing on the home switch of the simulated winch,
# CiA 402 homing mode 6; winch3 by set position), then moves it through MC_MoveAbsolute, MC_MoveRelative, MC_MoveVelocity,
# MC_Halt, MC_MoveVelocity back at half the speed and MC_Stop; each winch has its own targets and
# speeds, and all three run at once. "done" is TRUE when the three sequences ended.
# When a drive faults, its axis goes to ErrorStop (a WARNING; the PLC stays in RUN) and
# the program stops the other two with MC_Stop at their own deceleration ("stopped");
# try it with a scripted fault of winch2 at 2 s:
#   plc run io_config/winch_demo.yaml --virtual-time --duration 6 --no-hmi \
#     --set 'device_simulation.drive_faults=[{at_s: 2.0, device: drives, drive: winch2}]'
# Run it: plc run io_config/winch_demo.yaml --duration 20 --no-hmi (the
# device_simulation section below serves the three drives in-process; add
# --virtual-time to run faster than real time).
project:
  name: winch-demo
  description: two CANopen and one Modbus CiA 402 winch moved by PLCopen blocks from ST

tasks:
  main:
    interval_ms: 10
    watchdog_ms: 40

devices:
  drives:
    driver: canopen
    interface: virtual
    channel: winch_can0
    sync_period_ms: 10
    heartbeat_consumer_ms: 30
    drives:
      winch1: {node_id: 1, eds: eds/winch_drive.eds, heartbeat_ms: 10}
      winch2: {node_id: 2, eds: eds/winch_drive.eds, heartbeat_ms: 10}
  mb_drives:
    driver: modbus_drives
    host: 127.0.0.1
    port: 5022
    timeout_ms: 4
    retries: 0
    register_map: generic_cia402
    mode: csp
    fault_after_missed_cycles: 2
    drives:
      winch3: {device_id: 1}

axes:
  winch1:
    drive: drives.winch1
    counts_per_unit: 1000.0       # counts per mm of cable
    unit: mm
    mode: csp
    limits: {velocity: 250.0, acceleration: 2000.0, deceleration: 2000.0,
             jerk: 40000.0, position_min: 0.0, position_max: 1000.0}
    following_error_window: 5.0
    # The drive's own homing (CiA 402 mode 6), method 19: up onto the home switch at
    # switch_speed, back down through its edge at zero_speed; the edge then reads
    # offset in the drive and MC_Home.Position (100 mm) in the axis.
    homing: {method: drive, drive_method: 19, switch_speed: 50.0, zero_speed: 20.0,
             acceleration: 500.0, offset: 0.0}
  winch2:
    drive: drives.winch2
    counts_per_unit: 1000.0
    unit: mm
    mode: csp
    limits: {velocity: 250.0, acceleration: 1500.0, deceleration: 1000.0,
             jerk: 30000.0, position_min: 0.0, position_max: 1000.0}
    following_error_window: 5.0
    # Method 20: up through the edge of the home switch at zero_speed.
    homing: {method: drive, drive_method: 20, switch_speed: 50.0, zero_speed: 20.0,
             acceleration: 500.0, offset: 0.0}
  winch3:
    drive: mb_drives.winch3
    counts_per_unit: 512.0
    unit: mm
    mode: csp
    limits: {velocity: 150.0, acceleration: 800.0, deceleration: 800.0,
             jerk: 16000.0, position_min: -50.0, position_max: 500.0}
    following_error_window: 5.0
    feedback_delay_cycles: 2      # the position read in the exchange that writes the
                                  # set-point answers the one of the cycle before
    homing: {method: set_position}

st_sources: [winch_logic/winch_sequence.st]

variables:
  start: {type: BOOL, initial: true, writable: true, description: "FALSE holds the sequences at step 0"}
  done:  {type: BOOL, description: every winch finished its sequence}
  error: {type: BOOL, description: a block of a sequence reported an error}
  stopped: {type: BOOL, description: "an axis failed (ErrorStop) and every other one stopped"}
  winch1.step:        {type: INT, description: "sequence step (0 wait .. 100 done, 999 error)"}
  winch1.state:       {type: INT, description: "PLCopen state (0 Disabled .. 6 ErrorStop)"}
  winch1.position:    {type: LREAL, unit: mm}
  winch1.at_absolute: {type: LREAL, unit: mm, description: at rest after MC_MoveAbsolute}
  winch1.at_relative: {type: LREAL, unit: mm, description: at rest after MC_MoveRelative}
  winch1.at_halt:     {type: LREAL, unit: mm, description: at rest after MC_Halt}
  winch1.at_stop:     {type: LREAL, unit: mm, description: at rest after MC_Stop}
  winch2.step:        {type: INT, description: "sequence step (0 wait .. 100 done, 999 error)"}
  winch2.state:       {type: INT, description: "PLCopen state (0 Disabled .. 6 ErrorStop)"}
  winch2.position:    {type: LREAL, unit: mm}
  winch2.at_absolute: {type: LREAL, unit: mm, description: at rest after MC_MoveAbsolute}
  winch2.at_relative: {type: LREAL, unit: mm, description: at rest after MC_MoveRelative}
  winch2.at_halt:     {type: LREAL, unit: mm, description: at rest after MC_Halt}
  winch2.at_stop:     {type: LREAL, unit: mm, description: at rest after MC_Stop}
  winch3.step:        {type: INT, description: "sequence step (0 wait .. 100 done, 999 error)"}
  winch3.state:       {type: INT, description: "PLCopen state (0 Disabled .. 6 ErrorStop)"}
  winch3.position:    {type: LREAL, unit: mm}
  winch3.at_absolute: {type: LREAL, unit: mm, description: at rest after MC_MoveAbsolute}
  winch3.at_relative: {type: LREAL, unit: mm, description: at rest after MC_MoveRelative}
  winch3.at_halt:     {type: LREAL, unit: mm, description: at rest after MC_Halt}
  winch3.at_stop:     {type: LREAL, unit: mm, description: at rest after MC_Stop}

blocks:
  sequence:
    type: WINCH_DEMO
    inputs: {start: start}
    outputs:
      done: done
      error: error
      stopped: stopped
      w1_step: winch1.step
      w1_state: winch1.state
      w1_position: winch1.position
      w1_at_absolute: winch1.at_absolute
      w1_at_relative: winch1.at_relative
      w1_at_halt: winch1.at_halt
      w1_at_stop: winch1.at_stop
      w2_step: winch2.step
      w2_state: winch2.state
      w2_position: winch2.position
      w2_at_absolute: winch2.at_absolute
      w2_at_relative: winch2.at_relative
      w2_at_halt: winch2.at_halt
      w2_at_stop: winch2.at_stop
      w3_step: winch3.step
      w3_state: winch3.state
      w3_position: winch3.position
      w3_at_absolute: winch3.at_absolute
      w3_at_relative: winch3.at_relative
      w3_at_halt: winch3.at_halt
      w3_at_stop: winch3.at_stop

# The web HMI: each axis's status variables (written by the axis every cycle) in the
# variables table, their positions and velocities as trends.
hmi:
  title: Winch demo
  trends: [axes.winch1.position, axes.winch2.position, axes.winch3.position,
           axes.winch1.velocity, axes.winch2.velocity, axes.winch3.velocity]

trace:
  variables: [winch1.position, winch2.position, winch3.position, winch1.state,
              winch2.state, winch3.state, winch1.step, winch2.step, winch3.step, done]

# plc run serves the two CANopen drives (on python-can's in-process virtual bus) and
# the Modbus drive (pymodbus on 127.0.0.1, a port the OS assigns) in-process. Without
# this section plc run expects real drives.
device_simulation:
  home_switches:                  # one on each CANopen winch, at 10 mm from the start
    - {device: drives, drive: winch1, edge_counts: 10000}
    - {device: drives, drive: winch2, edge_counts: 10000}
