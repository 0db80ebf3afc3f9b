"""Jerk-limited (S-curve) velocity changes and point-to-point moves from any state.

Written from the kinematics of a third-order axis (jerk ``j`` bounded by ``J``,
acceleration by ``A``/``D``, velocity by ``V``):

- A **velocity change** from (v0, a0) to (v1, 0) ramps the acceleration at full jerk to
  a peak, holds it if the peak would pass the limit, and ramps it back to 0. Ramping
  a0 straight to 0 ends at ``v0 + a0 |a0| / (2 J)``; the change accelerates when v1 is
  above that and decelerates (the mirror image) when below. Its peak follows from
  ``dv = (2 a_p^2 - a0^2) / (2 J)`` (no hold), else the hold time from the remaining
  velocity.
- A **point-to-point move** from (p0, v0, a0) to rest on a target is a velocity change
  to a peak velocity ``vp``, a cruise at ``vp`` and a velocity change to rest. With
  ``vp = V`` and a cruise when the distance allows it; otherwise ``vp`` is found by
  bisection on the (continuous) distance of change + stop, with the leftover of the
  bisection covered by a cruise at ``vp``, so the move ends on the target. When even
  the slowest such move overshoots (the axis is already too fast for the target just
  beyond its stopping point) it stops first and then moves from rest.

Every move is planned from the state the axis is in, so a new command (an abort) never
steps the velocity or the acceleration. The velocity stays within
max(V, |v0| + a0^2 / (2 J)) and the acceleration within max(A, D, |a0|): over a limit
only when the command found the axis beyond it (lower limits given while moving: the
axis then slows down to them as fast as the new jerk allows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.motion.trajectory import Kinematics, Segment, Trajectory, displacement

_BISECTIONS = 100
_RELATIVE_TOLERANCE = 1e-13


@dataclass(frozen=True)
class MoveLimits:
    """Limits of one move (all finite and > 0).

    Attributes
    ----------
    velocity
        Peak velocity, units/s.
    acceleration
        Acceleration limit while the speed grows, units/s^2.
    deceleration
        Acceleration limit while the speed falls (and to stop), units/s^2.
    jerk
        Jerk limit, units/s^3.
    """

    velocity: float
    acceleration: float
    deceleration: float
    jerk: float

    def __post_init__(self) -> None:
        for name in ("velocity", "acceleration", "deceleration", "jerk"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: expected a finite number > 0, found {value}")


def velocity_change(v0: float, a0: float, v1: float, a_max: float,
                    j_max: float) -> list[Segment]:
    """Segments that take (v0, a0) to (v1, 0) at full jerk, the acceleration held at
    ``a_max`` where it would pass it.

    Parameters
    ----------
    v0, a0
        Start velocity (units/s) and acceleration (units/s^2).
    v1
        End velocity, units/s.
    a_max
        Acceleration limit of the change, units/s^2 (> 0).
    j_max
        Jerk limit, units/s^3 (> 0).

    Returns
    -------
    list of (duration s, jerk units/s^3)
        At most three segments.
    """
    v_zero = v0 + a0 * abs(a0) / (2.0 * j_max)
    # Mirror a decelerating change onto an accelerating one.
    s = 1.0 if v1 >= v_zero else -1.0
    a0s = s * a0
    dv = s * (v1 - v0)
    peak = math.sqrt(max(0.0, (2.0 * j_max * dv + a0s * a0s) / 2.0))
    if peak <= a_max:
        segments = [((peak - a0s) / j_max, s * j_max), (peak / j_max, -s * j_max)]
    else:
        # Up (or, when the change found the axis over the limit, down) to a_max.
        rise = abs(a_max - a0s) / j_max
        jerk = s * j_max if a_max >= a0s else -s * j_max
        dv_rise = 0.5 * (a0s + a_max) * rise
        dv_fall = a_max * a_max / (2.0 * j_max)
        hold = max(0.0, (dv - dv_rise - dv_fall) / a_max)
        segments = [(rise, jerk), (hold, 0.0), (a_max / j_max, -s * j_max)]
    return [seg for seg in segments if seg[0] > 0.0]


def stop_distance(state: Kinematics, deceleration: float, j_max: float) -> float:
    """Signed distance (units) the fastest jerk-limited stop from ``state`` covers."""
    segments = velocity_change(state.velocity, state.acceleration, 0.0, deceleration, j_max)
    return displacement(state.velocity, state.acceleration, segments)


def velocity_move(start: Kinematics, velocity: float, limits: MoveLimits) -> Trajectory:
    """From ``start`` to ``velocity`` (units/s, signed), then on at that velocity.

    The acceleration limit is ``limits.acceleration`` when the speed grows in the same
    direction, ``limits.deceleration`` otherwise (a slow-down, a reversal, a stop).
    """
    v0 = start.velocity
    speeding_up = abs(velocity) > abs(v0) and velocity * v0 >= 0.0
    a_max = limits.acceleration if speeding_up else limits.deceleration
    segments = velocity_change(v0, start.acceleration, velocity, a_max, limits.jerk)
    return Trajectory(start, segments, end_velocity=velocity)


def stop_move(start: Kinematics, limits: MoveLimits) -> Trajectory:
    """The fastest jerk-limited stop from ``start`` at ``limits.deceleration``."""
    segments = velocity_change(start.velocity, start.acceleration, 0.0,
                               limits.deceleration, limits.jerk)
    return Trajectory(start, segments, end_velocity=0.0)


def point_to_point(start: Kinematics, target: float, limits: MoveLimits) -> Trajectory:
    """From ``start`` to rest exactly on ``target`` (units).

    Parameters
    ----------
    start
        The state the axis is in (its last set-point).
    target
        End position, units.
    limits
        Velocity, acceleration, deceleration and jerk of the move.
    """
    p0, v0, a0 = start.position, start.velocity, start.acceleration
    j_max = limits.jerk
    stop = velocity_change(v0, a0, 0.0, limits.deceleration, j_max)
    gap = target - (p0 + displacement(v0, a0, stop))
    if gap == 0.0:
        return Trajectory(start, stop, end_position=target, end_velocity=0.0)
    s = 1.0 if gap > 0.0 else -1.0
    ahead = _forward(s * v0, s * a0, s * (target - p0), limits)
    if ahead is not None:
        segments = [(t, s * j) for t, j in ahead]
    else:
        from_rest = _forward(0.0, 0.0, abs(gap), limits)
        assert from_rest is not None  # from rest every distance >= 0 is reachable
        segments = stop + [(t, s * j) for t, j in from_rest]
    return Trajectory(start, segments, end_position=target, end_velocity=0.0)


def _forward(v0: float, a0: float, distance: float,
             limits: MoveLimits) -> list[Segment] | None:
    """Change to a peak velocity, cruise, stop: ``distance`` (>= 0) ahead, in the frame
    where the target is in the positive direction; None when every such move overshoots."""
    j_max = limits.jerk
    v_max = limits.velocity
    a_change = limits.acceleration if v_max >= v0 else limits.deceleration

    def plan(vp: float) -> tuple[list[Segment], list[Segment], float]:
        change = velocity_change(v0, a0, vp, a_change, j_max)
        stop = velocity_change(vp, 0.0, 0.0, limits.deceleration, j_max)
        return change, stop, displacement(v0, a0, change) + displacement(vp, 0.0, stop)

    change, stop, covered = plan(v_max)
    if covered <= distance:
        return [*change, ((distance - covered) / v_max, 0.0), *stop]
    v_low = max(v0 + a0 * abs(a0) / (2.0 * j_max), 0.0)
    if v_low > v_max:
        return None
    change, stop, covered = plan(v_low)
    if covered > distance:
        return None
    lo, hi = v_low, v_max
    for _ in range(_BISECTIONS):
        if hi - lo <= _RELATIVE_TOLERANCE * v_max:
            break
        mid = 0.5 * (lo + hi)
        mid_change, mid_stop, mid_covered = plan(mid)
        if mid_covered <= distance:
            lo, change, stop, covered = mid, mid_change, mid_stop, mid_covered
        else:
            hi = mid
    # What the bisection left is covered at the peak velocity, so the move ends on it.
    cruise_s = (distance - covered) / lo if lo > 0.0 else 0.0
    return [*change, (cruise_s, 0.0), *stop]
