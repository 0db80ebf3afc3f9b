"""An axis's feedback and scaling: drive counts to axis units and back.

The actual position is the drive's position actual value scaled by
``counts_per_unit`` less the homing offset (``MC_SetPosition``, ``MC_Home``); the
actual velocity is its change over the cycle.
"""

from __future__ import annotations

import math

DINT_MIN = -(2**31)
DINT_MAX = 2**31 - 1
EXACT_COUNTS = 2.0**52
"""Counts a float holds exactly: a coordinate shift never loses whole counts below."""


class AxisFeedback:
    """Actual position and velocity of one axis, and its homing offset.

    Parameters
    ----------
    counts_per_unit
        Drive counts per axis unit (non-zero; negative reverses the direction).
    """

    def __init__(self, counts_per_unit: float) -> None:
        self.counts_per_unit = counts_per_unit
        self.actual_position = 0.0
        """Actual position, units (drive counts scaled, homing offset applied)."""
        self.actual_velocity = 0.0
        """Actual velocity, units/s (from the change of the actual position)."""
        self.offset_counts = 0.0
        """Counts at the axis's position 0."""
        self._previous_counts: int | None = None

    def read(self, counts: int, dt_s: float, homing_speed: float | None = None) -> None:
        """The cycle's position actual value (counts); ``homing_speed`` (units/s): the
        drive homes itself, and a velocity beyond twice that is its position being
        redefined (CiA 402 homing sets it to the home offset), not a motion."""
        previous = self._previous_counts
        self._previous_counts = counts
        cpu = self.counts_per_unit
        self.actual_velocity = 0.0 if previous is None else (counts - previous) / cpu / dt_s
        self.actual_position = (counts - self.offset_counts) / cpu
        if homing_speed is not None and abs(self.actual_velocity) > 2.0 * homing_speed:
            self.actual_velocity = 0.0

    def counts(self, position: float) -> float:
        """Drive counts (unrounded) of axis position ``position`` (units)."""
        return position * self.counts_per_unit + self.offset_counts

    def in_dint(self, position: float) -> bool:
        """Axis position ``position`` (units) is a drive position (a DINT of counts)."""
        return DINT_MIN <= self.counts(position) <= DINT_MAX

    def target_counts(self, position: float) -> int:
        """The DINT target of axis position ``position`` (units), rounded, clamped."""
        return min(max(round(self.counts(position)), DINT_MIN), DINT_MAX)

    def counts_rate(self, per_unit: float) -> int:
        """A velocity, acceleration or deceleration (> 0, units) in whole drive counts
        (at least 1), for the drive's profile objects."""
        return max(1, round(per_unit * abs(self.counts_per_unit)))

    def coordinate_ok(self, position: float) -> bool:
        """A position the coordinates may be shifted to: finite, and within the counts
        a float holds exactly (so the homing offset never loses whole counts)."""
        return math.isfinite(position) and abs(position * self.counts_per_unit) \
            <= EXACT_COUNTS

    def shift(self, delta: float) -> None:
        """Move the coordinates by ``delta`` units: positions read ``delta`` more."""
        self.offset_counts -= delta * self.counts_per_unit
        self.actual_position += delta

    def home_at(self, home_counts: int, position: float, counts: int) -> None:
        """The drive's home (position actual = ``home_counts``) reads ``position``
        (units); ``counts`` is the present position actual value."""
        cpu = self.counts_per_unit
        self.offset_counts = home_counts - position * cpu
        self.actual_position = (counts - self.offset_counts) / cpu
