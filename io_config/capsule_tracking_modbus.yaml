# The capsule tracking machine with all four winch drives on Modbus TCP (CiA 402 objects
# in holding registers, io_config/register_maps/generic_cia402.yaml) instead of CANopen.
# Same logic and variable names as capsule_tracking.yaml: the motion axis does not care
# which bus a drive sits on. In simulation the drives are pymodbus servers on 127.0.0.1
# (their ports are chosen at start); on hardware, set each drive's host and port.
extends: capsule_tracking.yaml

project:
  name: capsule-tracking-modbus-drives

devices:
  drives: !replace
    driver: modbus_drives
    host: 127.0.0.1
    port: 5021
    timeout_ms: 4
    retries: 0
    register_map: generic_cia402
    mode: csp
    fault_after_missed_cycles: 2
    drives:
      winch1: {device_id: 1}
      winch2: {device_id: 2}
      winch3: {device_id: 3}
      winch4: {device_id: 4}
