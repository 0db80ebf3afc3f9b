"""The limits of one motion command: what its block gives, capped by the axis's."""

from __future__ import annotations

import math

from runtime.motion.scurve import MoveLimits


def capped_limits(axis: MoveLimits, velocity: float, acceleration: float,
                  deceleration: float, jerk: float) -> MoveLimits | None:
    """The command's limits, each capped by the axis's; 0 (for all but the velocity)
    means the axis limit. None when a value is not allowed (negative, not finite, a
    velocity of 0)."""
    values = []
    for given, cap, zero_ok in ((velocity, axis.velocity, False),
                                (acceleration, axis.acceleration, True),
                                (deceleration, axis.deceleration, True),
                                (jerk, axis.jerk, True)):
        if not math.isfinite(given) or given < 0.0 or (given == 0.0 and not zero_ok):
            return None
        values.append(cap if given == 0.0 else min(given, cap))
    return MoveLimits(*values)
