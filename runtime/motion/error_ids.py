"""The ``ErrorID`` codes of the motion blocks and the ``AxisErrorID`` of an axis.

16#41xx: a block's command was refused (the axis is unchanged). 16#42xx: the axis
itself went to ErrorStop; the blocks that had control of it report the same code.
"""

from __future__ import annotations

from enum import IntEnum


class McErrorId(IntEnum):
    """Documented ``ErrorID`` / ``AxisErrorID`` values (WORD)."""

    NONE = 0
    STATE_REFUSED = 0x4100
    """The axis's state does not allow the command (e.g. a move in Disabled, Stopping,
    Homing or ErrorStop; homing while moving)."""
    INVALID_PARAMETER = 0x4101
    """Velocity, acceleration, deceleration or jerk not finite and > 0, a position not
    finite (or, to set or home, beyond 2^52 counts), an unknown direction."""
    TARGET_OUTSIDE_LIMITS = 0x4102
    """The target position lies outside the axis's software position limits, or its
    counts outside the drive's DINT range."""
    BUFFER_MODE_UNSUPPORTED = 0x4103
    """Only ``BufferMode := 0`` (mcAborting) is supported."""
    NO_AXIS = 0x4104
    """The block is bound to no axis (its ``Axis`` parameter names none)."""
    RESET_FAILED = 0x4105
    """``MC_Reset``: the drive is still in Fault (or not at rest) after the reset time."""
    POWER_TIMEOUT = 0x4106
    """``MC_Power``: the drive did not reach Operation enabled in the power timeout."""
    INVALID_PARAMETER_NUMBER = 0x4107
    """``MC_ReadParameter`` / ``MC_WriteParameter``: no such parameter number, or (to
    write) a read-only one."""
    MODE_REFUSED = 0x4108
    """The axis's operating mode cannot run the command: ``MC_MoveVelocity`` on an
    axis in ``pp``, a discrete move (absolute, relative, additive) in ``pv``."""
    DRIVE_FAULT = 0x4200
    """The drive reports Fault (or Fault reaction active)."""
    DRIVE_NOT_READY = 0x4201
    """The drive's supervision reports a fault without a drive Fault: lost
    communication (PDO or heartbeat timeout), enable refused, position feedback BAD;
    in ``pp``, a profile not written or a set-point not acknowledged in time."""
    DRIVE_DISABLED = 0x4202
    """The drive left Operation enabled while the axis was powered."""
    FOLLOWING_ERROR = 0x4203
    """|set-point - actual position| exceeded the axis's following-error window."""
    SOFTWARE_LIMIT = 0x4204
    """A velocity move would have passed a software position limit; the axis stopped
    on it."""
    HOMING_FAILED = 0x4205
    """The drive's own homing (``homing: {method: drive}``) reported a homing error
    (statusword bit 13), did not start, or the drive did not take homing mode."""
