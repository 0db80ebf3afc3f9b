"""The CiA 402 objects the drivers use, by name: their index is written here only.

Subindex 0 unless said otherwise. The CANopen master reaches them by SDO and PDO, the
Modbus drives through a register map (:mod:`runtime.drivers.modbus.drive_register_map`),
the simulated drives serve them.
"""

from __future__ import annotations

from enum import IntEnum


class Cia402Object(IntEnum):
    """Index of a CiA 402 object (the value)."""

    ERROR_CODE = 0x603F
    """UINT16, the drive's last error (0 = none)."""
    CONTROLWORD = 0x6040
    STATUSWORD = 0x6041
    MODES_OF_OPERATION = 0x6060
    """INT8: 1 profile position, 3 profile velocity, 6 homing, 8 CSP."""
    MODES_OF_OPERATION_DISPLAY = 0x6061
    QUICK_STOP_OPTION = 0x605A
    POSITION_DEMAND = 0x6062
    POSITION_ACTUAL = 0x6064
    FOLLOWING_ERROR_WINDOW = 0x6065
    FOLLOWING_ERROR_TIMEOUT = 0x6066
    VELOCITY_ACTUAL = 0x606C
    TORQUE_ACTUAL = 0x6077
    TARGET_POSITION = 0x607A
    HOME_OFFSET = 0x607C
    SOFTWARE_POSITION_LIMIT = 0x607D
    """Subindex 1 the minimum, 2 the maximum position (counts)."""
    MAX_PROFILE_VELOCITY = 0x607F
    PROFILE_VELOCITY = 0x6081
    PROFILE_ACCELERATION = 0x6083
    PROFILE_DECELERATION = 0x6084
    QUICK_STOP_DECELERATION = 0x6085
    HOMING_METHOD = 0x6098
    HOMING_SPEEDS = 0x6099
    """Subindex 1 the speed during search for switch, 2 during search for zero."""
    HOMING_ACCELERATION = 0x609A
    INTERPOLATION_TIME_PERIOD = 0x60C2
    """Subindex 1 the units, 2 the power of ten (s)."""
    FOLLOWING_ERROR_ACTUAL = 0x60F4
    TARGET_VELOCITY = 0x60FF


HOMING_SPEED_SWITCH_SUB = 1
"""Subindex of 0x6099: speed during search for switch."""
HOMING_SPEED_ZERO_SUB = 2
"""Subindex of 0x6099: speed during search for zero."""

CSP_OBJECTS = (Cia402Object.CONTROLWORD, Cia402Object.STATUSWORD,
               Cia402Object.MODES_OF_OPERATION, Cia402Object.POSITION_ACTUAL,
               Cia402Object.TARGET_POSITION)
"""What a drive in cyclic synchronous position must have (subindex 0)."""
PP_OBJECTS = (Cia402Object.PROFILE_VELOCITY, Cia402Object.PROFILE_ACCELERATION,
              Cia402Object.PROFILE_DECELERATION)
"""The profile of a set-point in profile position."""
PV_OBJECTS = (Cia402Object.PROFILE_ACCELERATION, Cia402Object.PROFILE_DECELERATION,
              Cia402Object.TARGET_VELOCITY)
"""The ramps and the target in profile velocity."""
