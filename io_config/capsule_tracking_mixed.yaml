# A mixed machine: winches 1 and 2 on CANopen, winches 3 and 4 on Modbus TCP. The motion
# axis takes its four drives from both buses through the same CiA 402 variables; only
# the wiring names the device each drive is on.
extends: capsule_tracking.yaml

project:
  name: capsule-tracking-mixed-buses

devices:
  drives:
    drives: !replace
      winch1: {node_id: 1, eds: eds/winch_drive.eds, heartbeat_ms: 10}
      winch2: {node_id: 2, eds: eds/winch_drive.eds, heartbeat_ms: 10}
  mb_drives:
    driver: modbus_drives
    host: 127.0.0.1
    port: 5021
    timeout_ms: 4
    retries: 0
    register_map: generic_cia402
    drives:
      winch3: {device_id: 3}
      winch4: {device_id: 4}

blocks:
  axis:
    inputs:
      position_actual: [drives.winch1.position_actual, drives.winch2.position_actual,
                        mb_drives.winch3.position_actual, mb_drives.winch4.position_actual]
      operation_enabled: [drives.winch1.operation_enabled, drives.winch2.operation_enabled,
                          mb_drives.winch3.operation_enabled,
                          mb_drives.winch4.operation_enabled]
      drive_fault: [drives.winch1.fault, drives.winch2.fault, mb_drives.winch3.fault,
                    mb_drives.winch4.fault]
    outputs:
      drive_enable: [drives.winch1.enable, drives.winch2.enable, mb_drives.winch3.enable,
                     mb_drives.winch4.enable]
      target_position: [drives.winch1.target_position, drives.winch2.target_position,
                        mb_drives.winch3.target_position, mb_drives.winch4.target_position]

trace:
  variables: [sim.true_x_mm, sim.true_y_mm, tracking.magnet_x_mm, tracking.magnet_y_mm,
              axis.ee_x_mm, axis.ee_y_mm, drives.winch1.position_actual,
              drives.winch2.position_actual, mb_drives.winch3.position_actual,
              mb_drives.winch4.position_actual]

simulation:
  drive_devices: [drives, mb_drives]
