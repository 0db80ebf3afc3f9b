"""Scenario trajectories: shapes, speeds, bounds, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from tools.twin.intestine_path import INTESTINE_POINTS_MM, PAPER_BOX_MM
from tools.twin.scenarios import EeMode, Scenario, Scored, build_scenario


def test_helical_shape() -> None:
    plan = build_scenario(Scenario.HELICAL, centre_xy_mm=(10.0, -5.0))
    assert plan.ee_mode is EeMode.FIXED and plan.duration_s == 40.0
    assert plan.scored == (Scored.X, Scored.Y, Scored.Z)
    t = np.linspace(0, 40, 40001)
    pos, theta, _phi = plan.poses(t)
    assert pos[0, 2] == pytest.approx(50.0) and pos[-1, 2] == pytest.approx(35.0)
    r = np.hypot(pos[:, 0] - 10.0, pos[:, 1] + 5.0)
    assert r[0] == pytest.approx(0.0, abs=1e-12) and r.max() == pytest.approx(10.0)
    assert np.all(np.diff(r) >= -1e-12)
    angle = np.unwrap(np.arctan2(pos[1:, 1] + 5.0, pos[1:, 0] - 10.0))
    assert (angle[-1] - angle[0]) / (2 * np.pi) == pytest.approx(5.0, abs=1e-3)
    assert np.all(theta == 0.0)


def test_rotation_swings() -> None:
    plan = build_scenario("rotation")
    t = np.linspace(0, plan.duration_s, 8001)
    pos, theta, phi = plan.poses(t)
    assert plan.duration_s == 80.0 and plan.ee_mode is EeMode.FIXED
    np.testing.assert_allclose(pos[:, 2], 48.0)
    assert theta.min() == pytest.approx(20.0, abs=1e-3)
    assert theta.max() == pytest.approx(40.0, abs=1e-3)
    assert phi.min() == pytest.approx(-10.0, abs=1e-3)
    assert phi.max() == pytest.approx(10.0, abs=1e-3)
    assert Scored.AXIS in plan.scored
    axis = plan.pose_at(4.0).axis()
    assert np.linalg.norm(axis) == pytest.approx(1.0)


def test_jig_posts_and_dwell() -> None:
    plan = build_scenario("jig")
    posts = plan.waypoints_mm
    assert posts.shape == (64, 3) and plan.ee_mode is EeMode.TRACKING
    angles = np.degrees(np.arctan2(posts[:, 1], posts[:, 0])) % 360
    assert sorted(set(np.round(angles).astype(int))) == list(range(0, 360, 45))
    np.testing.assert_allclose(np.hypot(posts[:, 0], posts[:, 1]), 60.0)
    assert sorted(set(posts[:, 2])) == [45.0 + 5 * k for k in range(8)]
    t = np.arange(0, plan.duration_s, 0.01)
    pos, _, _ = plan.poses(t)
    scored = plan.scored_at(t)
    # While scored the magnet sits exactly on a post.
    d = np.min(np.linalg.norm(pos[scored][:, None, :] - posts[None], axis=2), axis=1)
    assert np.max(d) < 1e-9
    assert 0.35 < scored.mean() < 0.6
    assert np.max(np.linalg.norm(np.diff(pos, axis=0), axis=1)) / 0.01 < 100.0  # smooth


@pytest.mark.parametrize("speed_scale", [1.0, 2.5])
def test_intestine_path(speed_scale: float) -> None:
    plan = build_scenario("intestine", speed_scale=speed_scale)
    assert plan.waypoints_mm.shape == (23, 3)
    t = np.arange(0.0, plan.duration_s + 1e-9, 0.01)
    pos, _, _ = plan.poses(t)
    np.testing.assert_allclose(pos[:, 2], 40.0)
    assert np.all(np.abs(pos[:, 0]) <= PAPER_BOX_MM[0] / 2)
    assert np.all(np.abs(pos[:, 1]) <= PAPER_BOX_MM[1] / 2)
    moving = (t >= 1.0) & (t <= plan.duration_s - 1.0)
    p = pos[moving]
    length = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    mean_speed = length / (t[moving][-1] - t[moving][0])
    assert mean_speed == pytest.approx(18.53 * speed_scale, rel=0.01)
    # Constant speed: every 10 ms step covers the same distance.
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1) / 0.01
    assert steps.max() < 1.02 * 18.53 * speed_scale
    # The path passes through all 23 points.
    for q in INTESTINE_POINTS_MM:
        assert np.min(np.linalg.norm(pos[:, :2] - q, axis=1)) < 0.2 * speed_scale + 0.01


def test_intestine_explicit_speed_and_errors() -> None:
    assert build_scenario("intestine", speed_mm_s=50.0).speed_mm_s == 50.0
    with pytest.raises(ValueError, match="found -1"):
        build_scenario("intestine", speed_mm_s=-1.0)
    with pytest.raises(ValueError, match="found 'spiral'"):
        build_scenario("spiral")


def test_static_and_clamping_and_determinism() -> None:
    plan = build_scenario("static", centre_xy_mm=(3.0, 4.0))
    np.testing.assert_allclose(plan.pose_at(5.0).position_mm, [3.0, 4.0, 40.0])
    helix = build_scenario("helical")
    np.testing.assert_array_equal(helix.pose_at(99.0).position_mm, helix.pose_at(40.0).position_mm)
    a = build_scenario("intestine").poses(np.linspace(0, 60, 101))[0]
    b = build_scenario("intestine").poses(np.linspace(0, 60, 101))[0]
    np.testing.assert_array_equal(a, b)
