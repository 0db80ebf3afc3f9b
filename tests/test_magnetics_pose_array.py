"""Pose angles and tangent-plane updates; the sensor array geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from function_blocks.magnetics.axis_frame import axis_frame
from function_blocks.magnetics.pose import Pose, axis_from_angles
from function_blocks.magnetics.sensor_array import SensorArray


@pytest.mark.parametrize(("theta", "phi"), [(0.0, 0.0), (30.0, 45.0), (90.0, -120.0),
                                            (179.0, 10.0), (180.0, 0.0), (1e-9, 33.0)])
def test_axis_frame_is_orthonormal_and_right_handed(theta: float, phi: float) -> None:
    frame = axis_frame(axis_from_angles(theta, phi))
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(frame[:, 2], axis_from_angles(theta, phi), atol=1e-15)


def test_angles_round_trip() -> None:
    pose = Pose.from_angles([1.0, 2.0, 3.0], 35.0, -150.0)
    assert pose.theta_deg == pytest.approx(35.0)
    assert pose.phi_deg == pytest.approx(-150.0)
    np.testing.assert_allclose(pose.as_vector(), [1.0, 2.0, 3.0, 35.0, -150.0])


def test_tangent_step_at_the_pole_has_no_singularity() -> None:
    pose = Pose.from_angles([0.0, 0.0, 40.0], 0.0, 0.0)
    basis = pose.tangent_basis()
    for u in ([0.01, 0.0], [0.0, 0.01], [0.007, -0.007]):
        moved = pose.moved(np.zeros(3), np.array(u))
        assert np.linalg.norm(moved.axis) == pytest.approx(1.0)
        assert moved.theta_deg == pytest.approx(math.degrees(math.hypot(*u)), rel=1e-6)
        # The axis turned toward u1 t1 + u2 t2.
        direction = u[0] * basis[0] + u[1] * basis[1]
        assert float(moved.axis @ direction) > 0.0


def test_moved_turns_by_the_step_length() -> None:
    pose = Pose.from_angles([0.0, 0.0, 40.0], 50.0, 20.0)
    moved = pose.moved(np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.4]))
    angle = math.degrees(math.acos(float(pose.axis @ moved.axis)))
    assert angle == pytest.approx(math.degrees(0.5))
    np.testing.assert_allclose(moved.position_mm, [1.0, -2.0, 40.5])


def test_angle_jacobian_matches_finite_differences() -> None:
    pose = Pose.from_angles([0.0, 0.0, 40.0], 40.0, 70.0)
    h = 1e-6
    jac = np.empty((2, 2))
    for k in range(2):
        step = np.zeros(2)
        step[k] = h
        plus, minus = pose.moved(np.zeros(3), step), pose.moved(np.zeros(3), -step)
        jac[0, k] = math.radians(plus.theta_deg - minus.theta_deg) / (2 * h)
        jac[1, k] = math.radians(plus.phi_deg - minus.phi_deg) / (2 * h)
    np.testing.assert_allclose(pose.angle_jacobian(), jac, rtol=1e-5, atol=1e-8)


def test_pose_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match=r"found \(2,\)"):
        Pose(np.zeros(2), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="non-zero"):
        Pose(np.zeros(3), np.zeros(3))


def test_paper_grid_positions_and_names() -> None:
    array = SensorArray.grid()
    assert array.n_sensors == 25 and array.n_readings == 25
    assert array.names[0] == "hes00" and array.names[24] == "hes24"
    # hesNN, NN = 5 iy + ix, at ((ix-2) 8, (iy-2) 8, 0).
    np.testing.assert_allclose(array.positions_mm[7], [(2 - 2) * 8.0, (1 - 2) * 8.0, 0.0])
    np.testing.assert_allclose(array.positions_mm[0], [-16.0, -16.0, 0.0])
    np.testing.assert_allclose(array.positions_mm[4], [16.0, -16.0, 0.0])
    assert array.axes is not None
    np.testing.assert_allclose(array.axes, np.tile([0.0, 0.0, 1.0], (25, 1)))


def test_other_grids_and_three_axis_mode() -> None:
    array = SensorArray.grid(rows=2, cols=3, pitch_mm=10.0, three_axis=True)
    assert array.n_sensors == 6 and array.n_readings == 18 and array.three_axis
    np.testing.assert_allclose(array.positions_mm[:, 0], [-10, 0, 10, -10, 0, 10])
    np.testing.assert_allclose(array.positions_mm[:, 1], [-5, -5, -5, 5, 5, 5])
    np.testing.assert_array_equal(array.reading_sensor[:6], [0, 0, 0, 1, 1, 1])
    with pytest.raises(ValueError, match="expected axes of shape"):
        SensorArray(np.zeros((3, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="pitch_mm"):
        SensorArray.grid(pitch_mm=0.0)
