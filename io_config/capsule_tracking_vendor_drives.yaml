# The capsule tracking machine with vendor drives: four Northwind NM-S200 servos
# described by their own EDS (eds/nm_s200.eds: other parameter names, four PDOs per
# direction, manufacturer objects). Besides the CiA 402 roles the motion axis uses,
# TPDO2 brings each drive's velocity (0x606C) and torque (0x6077) into the process
# image as drives.winchN.velocity_actual (DINT, counts/s) and
# drives.winchN.torque_actual (INT, per mille of rated torque). Before configuring a
# drive the master checks its 0x1000 device type and 0x1018 vendor and product code
# against the EDS: another drive on that node id is a fault.
extends: capsule_tracking.yaml

project:
  name: capsule-tracking-vendor-drives

devices:
  drives:
    heartbeat_producer_ms: 100
    drives: !replace
      winch1:
        node_id: 1
        eds: eds/nm_s200.eds
        heartbeat_ms: 10
        tpdos:
          - objects: [Status Word, Actual Position]
          - objects:
              - {object: 0x606C, variable: velocity_actual}
              - {object: Torque Actual Value, variable: torque_actual}
      winch2:
        node_id: 2
        eds: eds/nm_s200.eds
        heartbeat_ms: 10
        tpdos:
          - objects: [Status Word, Actual Position]
          - objects:
              - {object: 0x606C, variable: velocity_actual}
              - {object: Torque Actual Value, variable: torque_actual}
      winch3:
        node_id: 3
        eds: eds/nm_s200.eds
        heartbeat_ms: 10
        tpdos:
          - objects: [Status Word, Actual Position]
          - objects:
              - {object: 0x606C, variable: velocity_actual}
              - {object: Torque Actual Value, variable: torque_actual}
      winch4:
        node_id: 4
        eds: eds/nm_s200.eds
        heartbeat_ms: 10
        tpdos:
          - objects: [Status Word, Actual Position]
          - objects:
              - {object: 0x606C, variable: velocity_actual}
              - {object: Torque Actual Value, variable: torque_actual}
