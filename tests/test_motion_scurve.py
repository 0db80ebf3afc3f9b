"""The jerk-limited profile generator: limits, exact arrival, continuity on an abort.

Peaks are checked on the continuous trajectory, exactly: within a segment of constant
jerk the acceleration is linear (extremes at the ends) and the velocity quadratic
(extremes at the ends or where the acceleration crosses 0), so every segment end and
every zero of the acceleration is evaluated.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from runtime.motion.scurve import (
    MoveLimits,
    point_to_point,
    stop_distance,
    stop_move,
    velocity_change,
    velocity_move,
)
from runtime.motion.trajectory import Kinematics, Trajectory, displacement, integrate

VELOCITY_OVER = 1.01
ACCELERATION_OVER = 1.02


def peaks(trajectory: Trajectory) -> tuple[float, float]:
    """Largest |velocity| and |acceleration| over the whole trajectory (exact)."""
    v_peak = abs(trajectory.start.velocity)
    a_peak = abs(trajectory.start.acceleration)
    for piece in trajectory.pieces():
        s = piece.state
        times = [piece.duration_s]
        if piece.jerk != 0.0:
            t_zero = -s.acceleration / piece.jerk
            if 0.0 < t_zero < piece.duration_s:
                times.append(t_zero)
        for t in times:
            _, v, a = integrate(s.position, s.velocity, s.acceleration, piece.jerk, t)
            v_peak = max(v_peak, abs(v))
            a_peak = max(a_peak, abs(a))
    return v_peak, a_peak


def integrated_end(trajectory: Trajectory) -> tuple[float, float, float]:
    """Where the segments themselves end (before the end state replaces it)."""
    pieces = trajectory.pieces()
    if not pieces:
        s = trajectory.start
        return s.position, s.velocity, s.acceleration
    last = pieces[-1]
    s = last.state
    return integrate(s.position, s.velocity, s.acceleration, last.jerk, last.duration_s)


limits_st = st.builds(
    MoveLimits,
    velocity=st.floats(1.0, 1000.0),
    acceleration=st.floats(10.0, 1e4),
    deceleration=st.floats(10.0, 1e4),
    jerk=st.floats(100.0, 1e6),
)
position_st = st.floats(-1000.0, 1000.0)


def assert_arrives(trajectory: Trajectory, target: float, scale: float) -> None:
    end = trajectory.sample(trajectory.duration_s)
    assert end.position == target
    assert end.velocity == 0.0 and end.acceleration == 0.0
    assert trajectory.sample(trajectory.duration_s + 5.0).position == target
    # The segments themselves end there: the end state replaces only rounding (of the
    # largest position the move passes: a new lower jerk may take the axis far away).
    scale = max([scale, *(abs(piece.state.position) for piece in trajectory.pieces())])
    p, v, a = integrated_end(trajectory)
    assert abs(p - target) <= 1e-9 * scale
    assert abs(v) <= 1e-9 * scale
    assert abs(a) <= 1e-6 * scale


@given(limits_st, position_st, position_st)
@example(MoveLimits(100.0, 1000.0, 1000.0, 1e4), 0.0, 0.0)
@example(MoveLimits(100.0, 1000.0, 1000.0, 1e4), 0.0, 1e-9)
def test_move_from_rest_respects_limits_and_arrives(limits: MoveLimits, start: float,
                                                    target: float) -> None:
    trajectory = point_to_point(Kinematics(start, 0.0, 0.0), target, limits)
    v_peak, a_peak = peaks(trajectory)
    assert v_peak <= limits.velocity * VELOCITY_OVER
    assert a_peak <= max(limits.acceleration, limits.deceleration) * ACCELERATION_OVER
    assert_arrives(trajectory, target, max(1.0, abs(start), abs(target)))


@given(limits_st, position_st)
def test_acceleration_and_deceleration_limits_apply_to_their_phases(
        limits: MoveLimits, target: float) -> None:
    trajectory = point_to_point(Kinematics(0.0, 0.0, 0.0), target, limits)
    for piece in trajectory.pieces():
        s = piece.state
        for t in (0.0, piece.duration_s):
            _, v, a = integrate(s.position, s.velocity, s.acceleration, piece.jerk, t)
            limit = limits.acceleration if v * a > 0.0 else limits.deceleration
            assert abs(a) <= limit * (1.0 + 1e-9)


@given(limits_st, position_st, position_st, st.floats(0.0, 1.0))
@example(MoveLimits(100.0, 1000.0, 1000.0, 1e4), 100.0, 99.0, 0.3)
@example(MoveLimits(100.0, 1000.0, 1000.0, 1e4), 100.0, 0.0, 0.5)
@example(MoveLimits(100.0, 1000.0, 100.0, 1e4), 30.0, 30.5, 0.1)
def test_abort_by_a_new_target_is_continuous_and_arrives(
        limits: MoveLimits, first: float, second: float, fraction: float) -> None:
    moving = point_to_point(Kinematics(0.0, 0.0, 0.0), first, limits)
    state = moving.sample(fraction * moving.duration_s)
    trajectory = point_to_point(state, second, limits)
    assert trajectory.sample(0.0) == state or not trajectory.pieces()
    v_peak, a_peak = peaks(trajectory)
    assert v_peak <= limits.velocity * VELOCITY_OVER
    assert a_peak <= max(limits.acceleration, limits.deceleration) * ACCELERATION_OVER
    # No step in velocity at the switch: one millisecond later it moved by at most
    # what the acceleration limit allows.
    dt = 1e-3
    after = trajectory.sample(dt)
    a_max = max(limits.acceleration, limits.deceleration) * ACCELERATION_OVER
    assert abs(after.velocity - state.velocity) <= a_max * dt + 1e-9
    assert_arrives(trajectory, second, max(1.0, abs(first), abs(second)))


@given(limits_st, position_st, st.floats(0.0, 1.0), st.floats(-1000.0, 1000.0))
def test_abort_by_a_velocity_move_reaches_the_velocity(
        limits: MoveLimits, first: float, fraction: float, velocity: float) -> None:
    moving = point_to_point(Kinematics(0.0, 0.0, 0.0), first, limits)
    state = moving.sample(fraction * moving.duration_s)
    velocity = max(-limits.velocity, min(limits.velocity, velocity))
    trajectory = velocity_move(state, velocity, limits)
    v_peak, a_peak = peaks(trajectory)
    assert v_peak <= limits.velocity * VELOCITY_OVER
    assert a_peak <= max(limits.acceleration, limits.deceleration) * ACCELERATION_OVER
    _, v_end, a_end = integrated_end(trajectory)
    assert abs(v_end - velocity) <= 1e-9 * max(1.0, limits.velocity)
    assert abs(a_end) <= 1e-6 * max(1.0, limits.acceleration)
    later = trajectory.sample(trajectory.duration_s + 2.0)
    assert later.velocity == velocity
    assert later.position == pytest.approx(trajectory.end.position + 2.0 * velocity)


@given(limits_st, position_st, st.floats(0.0, 1.0))
def test_stop_lands_where_stop_distance_says(limits: MoveLimits, first: float,
                                             fraction: float) -> None:
    moving = point_to_point(Kinematics(0.0, 0.0, 0.0), first, limits)
    state = moving.sample(fraction * moving.duration_s)
    trajectory = stop_move(state, limits)
    expected = state.position + stop_distance(state, limits.deceleration, limits.jerk)
    assert trajectory.end.position == pytest.approx(expected, abs=1e-9 * max(1.0, abs(first)))
    assert trajectory.end.velocity == 0.0
    _, a_peak = peaks(trajectory)
    assert a_peak <= max(limits.deceleration, abs(state.acceleration)) * (1.0 + 1e-9)


def test_trapezoid_figures_from_rest() -> None:
    # V 100, A 1000, J 10000: jerk phases 0.1 s, the acceleration holds 0.0 s (the
    # velocity gained by the two ramps, A^2/J = 100, is V); the speed-up covers
    # V * (V/A + A/J) / 2 = 10 each way: 50 cruises 30 at V, 0.3 s. 0.2 + 0.3 + 0.2.
    limits = MoveLimits(100.0, 1000.0, 1000.0, 1e4)
    trajectory = point_to_point(Kinematics(0.0, 0.0, 0.0), 50.0, limits)
    assert trajectory.duration_s == pytest.approx(0.7)
    assert trajectory.sample(0.35).velocity == pytest.approx(100.0)
    assert trajectory.sample(0.1).acceleration == pytest.approx(1000.0)
    assert trajectory.sample(0.6).acceleration == pytest.approx(-1000.0)


def test_velocity_change_holds_the_acceleration_at_its_limit() -> None:
    segments = velocity_change(0.0, 0.0, 300.0, 1000.0, 1e4)
    assert [round(t, 9) for t, _ in segments] == [0.1, 0.2, 0.1]
    assert displacement(0.0, 0.0, segments) == pytest.approx(
        300.0 * (300.0 / 1000.0 + 1000.0 / 1e4) / 2.0)


def test_reversal_from_full_speed_arrives_behind() -> None:
    limits = MoveLimits(100.0, 1000.0, 1000.0, 1e4)
    trajectory = point_to_point(Kinematics(0.0, 100.0, 0.0), -20.0, limits)
    positions = [trajectory.sample(k * 1e-3).position for k in range(2000)]
    assert max(positions) > 0.0  # it first stops going forward
    assert positions[-1] == -20.0
    assert math.isclose(peaks(trajectory)[0], 100.0)


def test_limits_refuse_non_positive_values() -> None:
    with pytest.raises(ValueError, match="jerk"):
        MoveLimits(1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="velocity"):
        MoveLimits(math.nan, 1.0, 1.0, 1.0)


@given(limits_st, limits_st, position_st, position_st, st.floats(0.0, 1.0))
@example(MoveLimits(19.0, 345.0, 392.0, 114021.0), MoveLimits(1.0, 11.0, 10.0, 101.0), 1.0,
         0.0, 0.5)
@example(MoveLimits(20.0, 400.0, 529.0, 76204.0), MoveLimits(1.0, 10.0, 10.0, 101.0), 1.0,
         0.0, 0.5)
def test_abort_with_other_limits_arrives_within_the_larger_ones(
        first_limits: MoveLimits, limits: MoveLimits, first: float, second: float,
        fraction: float) -> None:
    # A new move may lower the velocity or the acceleration: the axis slows down to
    # them (from beyond them only as fast as the new limits allow) and still lands.
    moving = point_to_point(Kinematics(0.0, 0.0, 0.0), first, first_limits)
    state = moving.sample(fraction * moving.duration_s)
    trajectory = point_to_point(state, second, limits)
    v_peak, a_peak = peaks(trajectory)
    assert v_peak <= max(limits.velocity, abs(state.velocity) + abs(state.acceleration) ** 2
                         / (2.0 * limits.jerk)) * VELOCITY_OVER
    assert a_peak <= max(limits.acceleration, limits.deceleration,
                         abs(state.acceleration)) * ACCELERATION_OVER
    assert_arrives(trajectory, second, max(1.0, abs(first), abs(second)))
