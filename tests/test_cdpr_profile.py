"""Velocity/acceleration-limited EE profile."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from function_blocks.cdpr.profile import TrapezoidProfile, braking_speed

DT = 0.01


def _run(profile: TrapezoidProfile, target: np.ndarray, cycles: int) -> np.ndarray:
    out = [profile.position_mm.copy()]
    for _ in range(cycles):
        out.append(profile.step(target, DT).copy())
    return np.array(out)


def _check_limits(path: np.ndarray, vmax: float, amax: float) -> None:
    v = np.diff(path, axis=0) / DT
    a = np.diff(np.vstack([np.zeros(2), v, np.zeros(2)]), axis=0) / DT
    assert np.max(np.linalg.norm(v, axis=1)) <= vmax * (1 + 1e-9)
    assert np.max(np.linalg.norm(a, axis=1)) <= amax * (1 + 1e-6)


@settings(max_examples=60, deadline=None)
@given(
    tx=st.floats(-400, 400), ty=st.floats(-400, 400),
    vmax=st.floats(5.0, 300.0), amax=st.floats(50.0, 5000.0),
)
# A full-speed last step that ends 1e-9 mm short: snapping it onto the target made the
# step 2e-8 faster than the limit (found by hypothesis on a new machine).
@example(tx=2.0, ty=6.103515625e-05, vmax=5.0, amax=500.0)
def test_lands_exactly_within_limits_without_overshoot(
    tx: float, ty: float, vmax: float, amax: float
) -> None:
    profile = TrapezoidProfile(vmax, amax)
    target = np.array([tx, ty])
    dist = math.hypot(tx, ty)
    t_min = dist / vmax + vmax / amax if dist > vmax**2 / amax else 2 * math.sqrt(dist / amax)
    cycles = int(t_min / DT) + 5
    path = _run(profile, target, cycles)
    assert np.all(path[-1] == target)
    assert profile.is_at(target)
    _check_limits(path, vmax, amax)
    # Straight line, monotonic approach, never past the target.
    remaining = np.linalg.norm(target - path, axis=1)
    assert np.all(np.diff(remaining) <= 1e-9)
    if dist > 0:
        along = path @ (target / dist)
        assert np.max(along) <= dist + 1e-9
    # Time-optimal within two cycles of the continuous trapezoid.
    first = int(np.argmax(np.all(path == target, axis=1)))
    assert first * DT <= t_min + 2 * DT + 1e-9


def test_braking_speed_stops_exactly() -> None:
    a = 1000.0
    for d in (0.0, 1e-4, 0.05, 0.1, 0.3, 1.0, 7.77, 100.0):
        v = braking_speed(d, a, DT)
        pos, speed = 0.0, v
        while speed > 1e-12:
            pos += speed * DT
            speed = max(speed - a * DT, 0.0)
            speed = min(speed, braking_speed(d - pos, a, DT))
        assert pos == pytest.approx(d, abs=1e-9)


def test_moving_target_and_stop() -> None:
    profile = TrapezoidProfile(100.0, 1000.0)
    path = [profile.position_mm.copy()]
    for k in range(300):
        target = np.array([50.0 * math.cos(k * DT), 50.0 * math.sin(2 * k * DT)])
        path.append(profile.step(target, DT).copy())
    for _ in range(30):
        path.append(profile.stop_step(DT).copy())
    arr = np.array(path)
    _check_limits(arr, 100.0, 1000.0)
    assert profile.is_at_rest()


def test_quick_stop_decelerates_at_max_accel() -> None:
    profile = TrapezoidProfile(100.0, 500.0)
    target = np.array([300.0, 0.0])
    for _ in range(50):
        profile.step(target, DT)
    assert profile.velocity_mm_s[0] == pytest.approx(100.0)
    speeds = []
    while not profile.is_at_rest():
        profile.stop_step(DT)
        speeds.append(profile.velocity_mm_s[0])
    assert np.diff(speeds) == pytest.approx(np.full(len(speeds) - 1, -5.0))
    assert len(speeds) == 20


def test_bad_limits() -> None:
    with pytest.raises(ValueError, match="max_speed_mm_s: expected a positive number, found 0"):
        TrapezoidProfile(0.0, 1.0)
