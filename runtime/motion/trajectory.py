"""A one-dimensional trajectory of piecewise-constant jerk, integrated exactly.

Each segment holds a jerk for a duration; the position, velocity and acceleration at
its start are integrated in closed form (a cubic), so sampling at any time costs one
polynomial and never accumulates rounding from cycle to cycle. After the last segment
the trajectory goes on at its end velocity (zero for a point-to-point move, whose end
position is then exactly the target).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

Segment = tuple[float, float]
"""(duration s, jerk units/s^3)."""

_ROUNDING = 1e-12
"""Relative size of what floating-point rounding leaves of a cancelled acceleration."""


@dataclass(frozen=True)
class Kinematics:
    """Position (units), velocity (units/s) and acceleration (units/s^2) at an instant."""

    position: float
    velocity: float
    acceleration: float


def integrate(position: float, velocity: float, acceleration: float, jerk: float,
              t_s: float) -> tuple[float, float, float]:
    """State after holding ``jerk`` for ``t_s`` from (position, velocity, acceleration).

    Returns
    -------
    tuple of float
        (position units, velocity units/s, acceleration units/s^2).
    """
    return (
        position + t_s * (velocity + t_s * (0.5 * acceleration + t_s * jerk / 6.0)),
        velocity + t_s * (acceleration + 0.5 * t_s * jerk),
        acceleration + t_s * jerk,
    )


def displacement(velocity: float, acceleration: float, segments: Sequence[Segment]) -> float:
    """Distance (units) covered by ``segments`` from (velocity, acceleration)."""
    p, v, a = 0.0, velocity, acceleration
    for duration, jerk in segments:
        p, v, a = integrate(p, v, a, jerk, duration)
    return p


@dataclass(frozen=True)
class Piece:
    """One segment of a trajectory: from ``start_s`` for ``duration_s`` at ``jerk``,
    starting in ``state``."""

    start_s: float
    duration_s: float
    jerk: float
    state: Kinematics


class Trajectory:
    """Segments of constant jerk from a start state, sampled by time since the start.

    Parameters
    ----------
    start
        State at time 0.
    segments
        (duration s, jerk units/s^3) in order; segments of zero duration are dropped.
    end_position
        Where the trajectory ends (units): replaces the integrated end position, which
        differs from it only by rounding (a move's target, hit exactly).
    end_velocity
        The velocity it goes on at after the last segment (units/s), replacing the
        integrated one likewise (a velocity move's commanded velocity, a stop's 0).
    """

    def __init__(self, start: Kinematics, segments: Sequence[Segment],
                 end_position: float | None = None,
                 end_velocity: float | None = None) -> None:
        self.start = start
        self._times: list[float] = []
        self._states: list[tuple[float, float, float]] = []
        self._jerks: list[float] = []
        self._durations: list[float] = []
        t = 0.0
        state = (start.position, start.velocity, start.acceleration)
        for duration, jerk in segments:
            if not duration > 0.0:
                continue
            self._times.append(t)
            self._states.append(state)
            self._jerks.append(jerk)
            self._durations.append(duration)
            p, v, a = integrate(*state, jerk, duration)
            if abs(a) <= _ROUNDING * (abs(state[2]) + abs(jerk) * duration):
                # A ramp planned to end at zero acceleration ends there: left at 1e-14,
                # a long cruise after it would integrate the rounding into the position.
                a = 0.0
            state = (p, v, a)
            t += duration
        self.duration_s = t
        """Time (s) from the start to the end of the last segment."""
        self.end = Kinematics(
            state[0] if end_position is None else end_position,
            state[1] if end_velocity is None else end_velocity,
            0.0,
        )
        """State at the end of the last segment (acceleration 0)."""
        self._index = 0

    def pieces(self) -> list[Piece]:
        """The segments with their start times and start states."""
        return [Piece(t, d, j, Kinematics(*state)) for t, d, j, state
                in zip(self._times, self._durations, self._jerks, self._states, strict=True)]

    def finished(self, t_s: float) -> bool:
        """Whether ``t_s`` (s since the start) is at or past the last segment's end."""
        return t_s >= self.duration_s

    def sample(self, t_s: float) -> Kinematics:
        """The state at ``t_s`` s since the start (the end state's motion after it).

        Sampling at increasing times costs O(1) per call; an earlier time restarts the
        segment search.
        """
        if t_s >= self.duration_s:
            end = self.end
            if end.velocity == 0.0:
                return end
            return Kinematics(end.position + end.velocity * (t_s - self.duration_s),
                              end.velocity, 0.0)
        times = self._times
        i = self._index
        if t_s < times[i]:
            i = 0
        last = len(times) - 1
        while i < last and times[i + 1] <= t_s:
            i += 1
        self._index = i
        p, v, a = integrate(*self._states[i], self._jerks[i], t_s - times[i])
        return Kinematics(p, v, a)
