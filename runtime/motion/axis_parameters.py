"""``MC_ReadParameter`` / ``MC_WriteParameter``: the PLCopen axis parameter numbers.

The numbers are PLCopen's (``MC_AxisParameter`` in TwinCAT's Tc2_MC2). Values are
LREAL in axis units; the BOOL parameters read 1.0 / 0.0 and take any non-zero value
as TRUE. The *System* limits are the YAML's, read-only; the *Appl* limits, which every
command is limited to, are writable within (0, System]. A write changes the commands
given after it, not a move already planned.
"""

from __future__ import annotations

import math
from dataclasses import replace
from enum import IntEnum

from runtime.motion.axis import McAxis
from runtime.motion.error_ids import McErrorId


class AxisParameter(IntEnum):
    """PLCopen ``MC_AxisParameter`` numbers."""

    COMMANDED_POSITION = 1
    SW_LIMIT_POS = 2
    SW_LIMIT_NEG = 3
    ENABLE_LIMIT_POS = 4
    ENABLE_LIMIT_NEG = 5
    ENABLE_POS_LAG_MONITORING = 6
    MAX_POSITION_LAG = 7
    MAX_VELOCITY_SYSTEM = 8
    MAX_VELOCITY_APPL = 9
    ACTUAL_VELOCITY = 10
    COMMANDED_VELOCITY = 11
    MAX_ACCELERATION_SYSTEM = 12
    MAX_ACCELERATION_APPL = 13
    MAX_DECELERATION_SYSTEM = 14
    MAX_DECELERATION_APPL = 15
    MAX_JERK_SYSTEM = 16
    MAX_JERK_APPL = 17


P = AxisParameter
_NUMBERS = frozenset(int(p) for p in AxisParameter)
_APPL_LIMITS = {P.MAX_VELOCITY_APPL: "velocity", P.MAX_ACCELERATION_APPL: "acceleration",
                P.MAX_DECELERATION_APPL: "deceleration", P.MAX_JERK_APPL: "jerk"}


def read_parameter(axis: McAxis, number: int) -> float | None:
    """The value of parameter ``number`` of ``axis`` (None: no such parameter)."""
    if number not in _NUMBERS:
        return None
    system = axis.config.limits()
    sup = axis.supervision
    values = {
        P.COMMANDED_POSITION: axis.setpoint.position,
        P.SW_LIMIT_POS: sup.sw_limit_pos,
        P.SW_LIMIT_NEG: sup.sw_limit_neg,
        P.ENABLE_LIMIT_POS: float(sup.sw_limit_pos_enabled),
        P.ENABLE_LIMIT_NEG: float(sup.sw_limit_neg_enabled),
        P.ENABLE_POS_LAG_MONITORING: float(sup.lag_monitoring),
        P.MAX_POSITION_LAG: sup.max_position_lag,
        P.MAX_VELOCITY_SYSTEM: system.velocity,
        P.MAX_VELOCITY_APPL: axis.limits.velocity,
        P.ACTUAL_VELOCITY: axis.actual_velocity,
        P.COMMANDED_VELOCITY: axis.setpoint.velocity,
        P.MAX_ACCELERATION_SYSTEM: system.acceleration,
        P.MAX_ACCELERATION_APPL: axis.limits.acceleration,
        P.MAX_DECELERATION_SYSTEM: system.deceleration,
        P.MAX_DECELERATION_APPL: axis.limits.deceleration,
        P.MAX_JERK_SYSTEM: system.jerk,
        P.MAX_JERK_APPL: axis.limits.jerk,
    }
    return values[AxisParameter(number)]


def write_parameter(axis: McAxis, number: int, value: float) -> McErrorId:
    """Set parameter ``number`` of ``axis`` to ``value``; NONE, or why it was refused."""
    if number not in _NUMBERS:
        return McErrorId.INVALID_PARAMETER_NUMBER
    parameter = AxisParameter(number)
    sup = axis.supervision
    if not math.isfinite(value):
        return McErrorId.INVALID_PARAMETER
    if parameter in _APPL_LIMITS:
        field = _APPL_LIMITS[parameter]
        if not 0.0 < value <= getattr(axis.config.limits(), field):
            return McErrorId.INVALID_PARAMETER
        axis.limits = replace(axis.limits, **{field: value})
    elif parameter is P.SW_LIMIT_POS:
        if not value > sup.sw_limit_neg:
            return McErrorId.INVALID_PARAMETER
        sup.sw_limit_pos = value
    elif parameter is P.SW_LIMIT_NEG:
        if not value < sup.sw_limit_pos:
            return McErrorId.INVALID_PARAMETER
        sup.sw_limit_neg = value
    elif parameter is P.ENABLE_LIMIT_POS:
        if value and not math.isfinite(sup.sw_limit_pos):
            return McErrorId.INVALID_PARAMETER
        sup.sw_limit_pos_enabled = bool(value)
    elif parameter is P.ENABLE_LIMIT_NEG:
        if value and not math.isfinite(sup.sw_limit_neg):
            return McErrorId.INVALID_PARAMETER
        sup.sw_limit_neg_enabled = bool(value)
    elif parameter is P.ENABLE_POS_LAG_MONITORING:
        if value and not sup.max_position_lag > 0.0:
            return McErrorId.INVALID_PARAMETER
        sup.lag_monitoring = bool(value)
    elif parameter is P.MAX_POSITION_LAG:
        if not value > 0.0:
            return McErrorId.INVALID_PARAMETER
        sup.max_position_lag = value
    else:
        return McErrorId.INVALID_PARAMETER_NUMBER
    return McErrorId.NONE
