# A conveyor cell from generic fieldbus devices and the IEC 61131-3 standard blocks:
#
# - "panel": a CiA 401 I/O module on CANopen (eds/io_module_401.eds): the start and
#   stop buttons are bits of its first digital input group 0x6000.1, the run and jam
#   lamps bits of its first output group 0x6200.1, a speed potentiometer its analog
#   input 0x6401.1 (counts, 0..32767);
# - "coupler": a Modbus TCP I/O coupler: two photo eyes as discrete inputs (FC2), the
#   motor contactor and a horn as coils (FC15), the motor current as an input register
#   (FC4, 0.01 A per count).
#
# Start latches the motor on, stop latches it off; the boxes out are counted (batch
# flag at batch_size); a box that stays in the entry eye for 2 s is a jam: horn and
# jam lamp until the next start.
# Run it: plc run io_config/conveyor_demo.yaml --virtual-time --duration 25 (the
# device_simulation section below serves the devices in-process), or against the
# simulators as their own processes (a CAN interface shared between processes, e.g.
# --set devices.panel.interface=socketcan --set devices.panel.channel=vcan0):
#   plc sim canopen io_config/conveyor_demo.yaml
#   plc sim coupler io_config/conveyor_demo.yaml
#   plc run io_config/conveyor_demo.yaml --set device_simulation.enabled=false
project:
  name: conveyor-demo
  description: CiA 401 panel and Modbus I/O coupler driving a conveyor with IEC blocks

tasks:
  main:
    interval_ms: 10
    watchdog_ms: 20
    blocks: [start_edge, run, box_edge, boxes, jam_timer, jam_alarm, run_lamp_copy,
             jam_lamp_copy]

devices:
  panel:
    driver: canopen
    interface: virtual
    channel: conveyor_can0
    sync_period_ms: 10
    heartbeat_consumer_ms: 30
    heartbeat_producer_ms: 100
    nodes:
      panel:
        node_id: 10
        eds: eds/io_module_401.eds
        profile: cia401
        heartbeat_ms: 10
        tpdos:
          - objects:
              - {object: "0x6000.1", bits: {start_button: 0, stop_button: 1}}
          - objects:
              - {object: "0x6401.1", variable: speed_pot, address: "%IW20"}
        rpdos:
          - objects:
              - {object: "0x6200.1", bits: {run_lamp: 0, jam_lamp: 1}}
  coupler:
    driver: modbus
    transport: tcp
    host: 127.0.0.1
    port: 5502
    device_id: 1
    timeout_ms: 20
    stale_after_ms: 100
    blocks:
      eyes:
        function: read_discrete_inputs
        address: 0
        count: 2
        points:
          entry_eye: {at: 0, address: "%IX0.0", description: box at the entry}
          exit_eye: {at: 1, address: "%IX0.1", description: box at the exit}
      actuators:
        function: write_coils
        address: 0
        count: 2
        points:
          motor: {at: 0, address: "%QX0.0", description: motor contactor}
          horn: {at: 1, address: "%QX0.1"}
      current:
        function: read_input_registers
        address: 0
        count: 1
        period_cycles: 10
        points:
          motor_current: {at: 0, scale: 0.01, unit: A}

variables:
  start_pulse: {type: BOOL}
  box_pulse:   {type: BOOL}
  batch_done:  {type: BOOL}
  box_count:   {type: INT, description: boxes out since the last start}
  jam:         {type: BOOL}
  batch_size:  {type: INT, initial: 20, writable: true, min: 1, max: 1000}
  jam_time:    {type: TIME, initial: 2.0, writable: true, min: 0.1, max: 60.0, unit: s}

blocks:
  start_edge:
    type: R_TRIG
    inputs: {CLK: panel.panel.start_button}
    outputs: {Q: start_pulse}
  run:
    type: RS
    inputs: {S: start_pulse, R1: panel.panel.stop_button}
    outputs: {Q1: coupler.motor}
  box_edge:
    type: F_TRIG
    inputs: {CLK: coupler.exit_eye}
    outputs: {Q: box_pulse}
  boxes:
    type: CTU
    inputs: {CU: box_pulse, R: start_pulse, PV: batch_size}
    outputs: {Q: batch_done, CV: box_count}
  jam_timer:
    type: TON
    inputs: {IN: coupler.entry_eye, PT: jam_time}
    outputs: {Q: jam}
  jam_alarm:
    type: SR
    inputs: {S1: jam, R: start_pulse}
    outputs: {Q1: coupler.horn}
  run_lamp_copy:
    type: TON
    inputs: {IN: coupler.motor, PT: 0.0}
    outputs: {Q: panel.panel.run_lamp}
  jam_lamp_copy:
    type: TON
    inputs: {IN: coupler.horn, PT: 0.0}
    outputs: {Q: panel.panel.jam_lamp}

trace:
  variables: [coupler.motor, coupler.entry_eye, coupler.exit_eye, box_count,
              coupler.horn]

# plc run serves the panel, the coupler and the belt in-process (the panel's CAN bus is
# python-can's in-process virtual bus); a scripted operator presses start at 0.5 s and
# stop at 20 s. Without this section, plc run expects real devices.
device_simulation:
  plant: {kind: conveyor, device: coupler}
  operator:
    - {at_s: 0.5, device: panel, node_id: 10, object: "0x6000.1", value: 1}
    - {at_s: 0.6, device: panel, node_id: 10, object: "0x6000.1", value: 0}
    - {at_s: 20.0, device: panel, node_id: 10, object: "0x6000.1", value: 2}
    - {at_s: 20.1, device: panel, node_id: 10, object: "0x6000.1", value: 0}

# The PLC as a Modbus TCP server for a SCADA or another PLC: the box count and the
# motor state to read, the batch size and jam time to write (checked like HMI writes,
# applied at the next cycle boundary).
modbus_server:
  host: 127.0.0.1
  port: 1502
  input_registers:
    - {address: 0, variable: box_count}
  holding_registers:
    - {address: 0, variable: batch_size, writable: true}
    - {address: 1, variable: jam_time, data_type: float32, writable: true}
  discrete_inputs:
    - {address: 0, variable: coupler.motor}
    - {address: 1, variable: coupler.horn}
