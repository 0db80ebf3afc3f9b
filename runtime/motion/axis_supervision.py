"""An axis's supervision: the drive's faults, software limits and following error.

Checked each cycle after the feedback, in this order: the drive in Fault, the drive's
own supervision reporting a fault (lost communication, enable refused), position
feedback of BAD quality, the drive leaving Operation enabled while powered, a
following error beyond the window (csp: the set-point sent
``feedback_delay_cycles`` ago against the latched position) or reported by the
drive (statusword bit 13). Software limits are checked by the moves that would pass
them (:meth:`AxisSupervision.passes_limit`).
"""

from __future__ import annotations

import math
from collections import deque

from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import FOLLOWING_ERROR_BIT, Cia402State
from runtime.motion.axis_config import AxisConfig
from runtime.motion.error_ids import McErrorId
from runtime.motion.scurve import MoveLimits, stop_distance
from runtime.motion.trajectory import Kinematics
from runtime.process_image import Quality

DRIVE_FAULT_CODES = (Cia402State.FAULT.value, Cia402State.FAULT_REACTION_ACTIVE.value)
_FOLLOWING_ERROR_BIT = int(FOLLOWING_ERROR_BIT)
"""Statusword bit 13 as a plain int (an IntFlag operation costs the cycle)."""

AxisError = tuple[McErrorId, bool]
"""An error found and whether the axis stops on a ramp (an error the drive did not
cause) or with the set-point following the drive."""


def drive_faulted(d: DriveVariables) -> bool:
    """The drive is in Fault (or its reaction) or its supervision reports a fault."""
    return int(d.state.value) in DRIVE_FAULT_CODES or bool(d.fault.value)


class AxisSupervision:
    """Software limits, following-error window and the set-points sent (for the lag).

    Parameters
    ----------
    config
        The axis's YAML settings (limits, window, feedback delay).
    """

    def __init__(self, config: AxisConfig) -> None:
        self.sw_limit_neg = config.position_min
        self.sw_limit_pos = config.position_max
        """Software position limits, units (in force while enabled)."""
        self.sw_limit_neg_enabled = math.isfinite(config.position_min)
        self.sw_limit_pos_enabled = math.isfinite(config.position_max)
        self.max_position_lag = config.following_error_window
        """Following-error window, units (in force while lag monitoring is on)."""
        self.lag_monitoring = config.following_error_window > 0.0
        self.delay_cycles = config.feedback_delay_cycles
        self.sent: deque[float] = deque(maxlen=config.feedback_delay_cycles)
        """The set-point positions sent, oldest first (units)."""

    @property
    def position_min(self) -> float:
        """The negative software limit in force, units (-inf: none)."""
        return self.sw_limit_neg if self.sw_limit_neg_enabled else -math.inf

    @property
    def position_max(self) -> float:
        """The positive software limit in force, units (inf: none)."""
        return self.sw_limit_pos if self.sw_limit_pos_enabled else math.inf

    @property
    def following_error_window(self) -> float:
        """The following-error window in force, units (0: off)."""
        return self.max_position_lag if self.lag_monitoring else 0.0

    def drive_error(self, d: DriveVariables, enabled: bool) -> AxisError | None:
        """The drive's own faults; with ``enabled`` (the axis is not Disabled) also
        BAD position feedback and Operation enabled lost."""
        if int(d.state.value) in DRIVE_FAULT_CODES:
            return McErrorId.DRIVE_FAULT, False
        if bool(d.fault.value):
            return McErrorId.DRIVE_NOT_READY, False
        if not enabled:
            return None
        if d.position_actual.quality is Quality.BAD:
            return McErrorId.DRIVE_NOT_READY, False
        if not bool(d.operation_enabled.value):
            return McErrorId.DRIVE_DISABLED, False
        return None

    def following_error(self, d: DriveVariables, csp: bool, actual_position: float) -> bool:
        """Beyond the window (csp), or the drive's own following error (bit 13)."""
        return (csp and self._lag_exceeded(actual_position)) \
            or bool(int(d.statusword.value) & _FOLLOWING_ERROR_BIT)

    def _lag_exceeded(self, actual_position: float) -> bool:
        window = self.following_error_window
        sent = self.sent
        if window <= 0.0 or len(sent) < self.delay_cycles:
            return False
        # The oldest set-point kept is the one the latched position answers.
        return abs(sent[0] - actual_position) > window

    def passes_limit(self, sample: Kinematics, limits: MoveLimits) -> bool:
        """Stopping from ``sample`` at the axis's deceleration would pass a limit."""
        stop_at = sample.position + stop_distance(sample, limits.deceleration, limits.jerk)
        return not self.position_min <= stop_at <= self.position_max

    def velocity_passes_limit(self, position: float, velocity: float, dt_s: float,
                              deceleration: float) -> bool:
        """Profile velocity: stopping from the present velocity at ``deceleration``,
        after the cycles the command takes to reach the drive, would pass a limit."""
        v = velocity
        reach = v * dt_s * (2 + self.delay_cycles)
        stop_at = position + reach + v * abs(v) / (2.0 * deceleration)
        return not self.position_min <= stop_at <= self.position_max

    def within(self, target: float) -> bool:
        """``target`` (units) is within the software limits in force."""
        return self.position_min <= target <= self.position_max

    def shift(self, delta: float) -> None:
        """The coordinates moved by ``delta`` units: so did the set-points sent."""
        sent = self.sent
        for k in range(len(sent)):
            sent[k] += delta
