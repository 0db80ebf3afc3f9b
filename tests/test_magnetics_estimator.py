"""LM estimator: convergence, cold start, invalid channels, scale, LOST, accuracy."""

from __future__ import annotations

import magpylib as magpy
import numpy as np
import pytest

from function_blocks.magnetics.cramer_rao import cramer_rao_bound
from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.dipole import DipoleModel
from function_blocks.magnetics.estimate_result import EstimateStatus
from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.estimator_options import EstimatorOptions
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from function_blocks.magnetics.tracker import PoseTracker

ARRAY = SensorArray.grid()
NOISE = 0.01


def angle_between_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


@pytest.mark.parametrize("model", [DipoleModel(), CylinderModel()])
@pytest.mark.parametrize(("pos", "theta", "phi"), [
    ([0.0, 0.0, 40.0], 0.0, 0.0),
    ([12.0, -8.0, 55.0], 30.0, 140.0),
    ([-20.0, 15.0, 35.0], 70.0, -60.0),
    ([5.0, 5.0, 80.0], 150.0, 20.0),
])
def test_cold_start_finds_the_magnet(model: DipoleModel | CylinderModel, pos: list[float],
                                     theta: float, phi: float) -> None:
    est = LmEstimator(model, ARRAY)
    true = Pose.from_angles(pos, theta, phi)
    y = est.measurement.predict(true)
    result = est.solve(y)
    assert result.status is EstimateStatus.OK, result.message
    assert result.cold_started
    np.testing.assert_allclose(result.pose.position_mm, true.position_mm, atol=1e-3)
    assert angle_between_deg(result.pose.axis, true.axis) < 1e-3
    # Noise-free data: the solver stops once a further step would gain less than a
    # hundredth of one noise variance (0.01 mT rms), far below the noise itself.
    assert result.residual_rms_mT < 1e-4


def test_warm_start_is_well_defined_at_theta_zero() -> None:
    est = LmEstimator(CylinderModel(), ARRAY)
    true = Pose.from_angles([1.0, 2.0, 45.0], 0.0, 0.0)
    y = est.measurement.predict(true)
    result = est.solve(y, initial=Pose.from_angles([1.5, 1.6, 46.0], 3.0, 170.0))
    assert result.status is EstimateStatus.OK
    assert angle_between_deg(result.pose.axis, true.axis) < 1e-4
    assert result.iterations <= 8
    assert np.all(np.isfinite(result.covariance[:4, :4]))


def test_invalid_and_nan_channels_are_ignored() -> None:
    est = LmEstimator(CylinderModel(), ARRAY)
    true = Pose.from_angles([4.0, -6.0, 42.0], 20.0, 45.0)
    y = est.measurement.predict(true)
    y_bad = y.copy()
    y_bad[[0, 7, 12]] = [500.0, -300.0, 0.0]  # broken channels, marked invalid
    y_bad[20] = np.nan                         # NaN counts as invalid by itself
    valid = np.ones(25, dtype=bool)
    valid[[0, 7, 12]] = False
    for initial in (None, Pose.from_angles([5.0, -5.0, 44.0], 25.0, 40.0)):
        result = est.solve(y_bad, valid, initial)
        assert result.status is EstimateStatus.OK, result.message
        np.testing.assert_allclose(result.pose.position_mm, true.position_mm, atol=1e-3)
    # Without the mask the broken channels spoil the fit.
    spoiled = est.solve(np.where(np.isnan(y_bad), 0.0, y_bad),
                        initial=Pose.from_angles([5.0, -5.0, 44.0], 25.0, 40.0))
    assert spoiled.status is EstimateStatus.LOST


def test_too_few_valid_channels_is_lost_not_an_exception() -> None:
    est = LmEstimator(DipoleModel(), ARRAY)
    valid = np.zeros(25, dtype=bool)
    valid[:4] = True
    result = est.solve(np.ones(25), valid)
    assert result.status is EstimateStatus.LOST
    assert "valid readings" in result.message


def test_shape_errors_say_what_arrived() -> None:
    est = LmEstimator(DipoleModel(), ARRAY)
    with pytest.raises(ValueError, match=r"expected measured of shape \(25,\), found \(24,\)"):
        est.solve(np.ones(24))
    with pytest.raises(ValueError, match=r"found \(5,\)"):
        est.solve(np.ones(25), np.ones(5, dtype=bool))


def test_fit_scale_recovers_an_unknown_moment() -> None:
    model = CylinderModel()
    true = Pose.from_angles([-5.0, 3.0, 50.0], 15.0, 100.0)
    y = 0.83 * LmEstimator(model, ARRAY).measurement.predict(true)
    fixed = LmEstimator(model, ARRAY).solve(y)
    assert abs(fixed.pose.position_mm[2] - 50.0) > 1.0  # a wrong moment biases z
    est = LmEstimator(model, ARRAY, EstimatorOptions(fit_scale=True))
    result = est.solve(y)
    assert result.status is EstimateStatus.OK, result.message
    assert result.scale == pytest.approx(0.83, rel=1e-5)
    np.testing.assert_allclose(result.pose.position_mm, true.position_mm, atol=1e-3)


def test_three_axis_mode() -> None:
    array = SensorArray.grid(3, 3, 10.0, three_axis=True)
    est = LmEstimator(CylinderModel(), array)
    true = Pose.from_angles([2.0, -3.0, 40.0], 50.0, 10.0)
    y = est.measurement.predict(true).reshape(9, 3)
    result = est.solve(y)
    assert result.status is EstimateStatus.OK
    np.testing.assert_allclose(result.pose.position_mm, true.position_mm, atol=1e-3)


def test_no_magnet_and_jump_are_lost_then_recovered() -> None:
    rng = np.random.default_rng(5)
    est = LmEstimator(CylinderModel(), ARRAY)
    tracker = PoseTracker(est)
    assert tracker.step(rng.normal(0.0, NOISE, 25)).status is EstimateStatus.LOST
    a = Pose.from_angles([0.0, 0.0, 45.0], 10.0, 0.0)
    b = Pose.from_angles([-30.0, 25.0, 60.0], 60.0, 200.0)
    for _ in range(3):
        r = tracker.step(est.measurement.predict(a) + rng.normal(0.0, NOISE, 25))
    assert r.status is EstimateStatus.OK
    statuses = []
    for _ in range(3):
        r = tracker.step(est.measurement.predict(b) + rng.normal(0.0, NOISE, 25))
        statuses.append(r.status)
    # Either the warm start follows the jump or the loss is seen and the cold start
    # at the next sample finds the magnet: within three samples it is tracked again.
    assert statuses[-1] is EstimateStatus.OK
    assert np.linalg.norm(r.pose.position_mm - b.position_mm) < 1.0


def test_pose_outside_the_volume_is_lost() -> None:
    est = LmEstimator(DipoleModel(), ARRAY)
    true = Pose.from_angles([0.0, 0.0, 45.0], 0.0, 0.0)
    y = est.measurement.predict(true)
    narrow = LmEstimator(DipoleModel(), ARRAY, EstimatorOptions(
        volume=est.options.volume.__class__(z_min_mm=20.0, z_max_mm=40.0)))
    result = narrow.solve(y, initial=true)
    assert result.status is EstimateStatus.LOST
    assert "outside" in result.message


def test_dipole_fit_to_exact_cylinder_data_is_not_lost() -> None:
    cyl = LmEstimator(CylinderModel(), ARRAY)
    true = Pose.from_angles([3.0, 2.0, 40.0], 10.0, 30.0)
    result = LmEstimator(DipoleModel(), ARRAY).solve(cyl.measurement.predict(true))
    assert result.status is EstimateStatus.OK, result.message
    assert np.linalg.norm(result.pose.position_mm - true.position_mm) < 3.0


@pytest.mark.parametrize("model", [DipoleModel(), CylinderModel()])
def test_rmse_reaches_the_cramer_rao_bound(model: DipoleModel | CylinderModel) -> None:
    rng = np.random.default_rng(21)
    est = LmEstimator(model, ARRAY)
    true = Pose.from_angles([4.0, -3.0, 45.0], 25.0, 40.0)
    clean = est.measurement.predict(true)
    tracker = PoseTracker(est)
    errors = []
    for _ in range(250):
        r = tracker.step(clean + rng.normal(0.0, NOISE, 25))
        errors.append(r.pose.as_vector() - true.as_vector())
    rmse = np.sqrt(np.mean(np.square(errors), axis=0))
    bound = cramer_rao_bound(model, ARRAY, true, NOISE)
    ratio = rmse / bound
    # 250 samples: the sample RMSE scatters by ~ +-10 % around the bound.
    assert np.all(ratio < 1.2), ratio
    assert np.all(ratio > 0.8), ratio
    # The reported covariance agrees with the bound at the solution.
    np.testing.assert_allclose(np.sqrt(np.diag(r.covariance)), bound, rtol=0.05)


def test_helical_on_magpylib_data_with_gain_errors() -> None:
    rng = np.random.default_rng(8)
    n = 160
    s = np.linspace(0.0, 1.0, n)
    angle = 2.0 * np.pi * 5.0 * s
    path = np.column_stack([10.0 * s * np.cos(angle), 10.0 * s * np.sin(angle), 50.0 - 15.0 * s])
    sensors_m = ARRAY.positions_mm / 1000.0
    gain = 1.0 + rng.uniform(-0.005, 0.005, 25)
    tracker = PoseTracker(LmEstimator(CylinderModel(), ARRAY))
    errors = []
    for p in path:
        magnet = magpy.magnet.Cylinder(polarization=(0.0, 0.0, 1.32), dimension=(0.02, 0.01),
                                       position=p / 1000.0)
        bz = np.asarray(magnet.getB(sensors_m))[:, 2] * 1000.0
        r = tracker.step(gain * bz + rng.normal(0.0, NOISE, 25))
        assert r.status is EstimateStatus.OK, r.message
        errors.append(r.pose.position_mm - p)
    rmse = np.sqrt(np.mean(np.square(errors), axis=0))
    assert np.all(rmse < 0.3), rmse


def test_cramer_rao_grows_with_noise_and_distance() -> None:
    model = CylinderModel()
    near = cramer_rao_bound(model, ARRAY, Pose.from_angles([0, 0, 40.0], 20.0, 0.0), NOISE)
    far = cramer_rao_bound(model, ARRAY, Pose.from_angles([0, 0, 70.0], 20.0, 0.0), NOISE)
    noisy = cramer_rao_bound(model, ARRAY, Pose.from_angles([0, 0, 40.0], 20.0, 0.0), 0.02)
    assert np.all(far > near)
    np.testing.assert_allclose(noisy, 2.0 * near, rtol=1e-12)


@pytest.mark.parametrize("model", [DipoleModel(), CylinderModel()])
@pytest.mark.parametrize("three_axis", [False, True])
def test_jacobian_matches_finite_differences(model: DipoleModel | CylinderModel,
                                             three_axis: bool) -> None:
    from function_blocks.magnetics.measurement_model import MeasurementModel

    array = SensorArray.grid(5, 5, 8.0, three_axis=three_axis)
    meas = MeasurementModel(model, array)
    pose = Pose.from_angles([8.4, 0.2, 45.6], 14.6, 12.5)
    _, jac = meas.evaluate(pose, 1.3)
    jac = jac.copy()
    h = 1e-5
    num = np.empty_like(jac)
    for k in range(5):
        d = np.zeros(5)
        d[k] = h
        plus = meas.predict(pose.moved(d[:3], d[3:]), 1.3)
        minus = meas.predict(pose.moved(-d[:3], -d[3:]), 1.3)
        num[:, k] = (plus - minus) / (2 * h)
    num[:, 5] = meas.predict(pose, 1.0)
    err = np.abs(jac - num).max(axis=0) / np.abs(jac).max(axis=0)
    assert err.max() < 1e-5, err
