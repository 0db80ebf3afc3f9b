"""Bundle self-calibration of the Hall array: gains, offsets and the magnet's pose.

Synthetic recordings come from the twin's magpylib field (an implementation
independent of the fit's own model), with seeded random gains, offsets and a random
magnet pose.
"""

from __future__ import annotations

import numpy as np
import pytest

from function_blocks.magnetics.array_calibration_fit import (
    CalibrationFitError,
    CalibrationFitOptions,
    ChannelFlag,
    ScaleConstraint,
    fit_array_calibration,
)
from function_blocks.magnetics.calibration_pattern import grid_pattern
from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.sensor_array import SensorArray
from tools.twin.hall_array import HallArray
from tools.twin.magnet_field import CylinderBzField, CylinderMagnet

NOISE_MT = 0.010 / np.sqrt(80.0)  # 80-sample averages of the standard Hall noise


def _recording(seed: int, gain_spread: float = 0.02, offsets_mT: float = 0.05,
               side: int = 6, half_width_mm: float = 20.0,
               far: bool = False, fk_map: np.ndarray | None = None,
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(ee (K, 2), readings (K, 25), gains, offsets, magnet position) of one draw."""
    rng = np.random.default_rng(seed)
    field = CylinderBzField(CylinderMagnet(), HallArray().positions_mm())
    magnet = np.array([rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(35, 50)])
    if far:
        magnet[2] = 400.0
    theta, phi = rng.uniform(0.0, 25.0), rng.uniform(-180.0, 180.0)
    ee = grid_pattern(magnet[:2] + rng.normal(0.0, 3.0, 2), half_width_mm, side)
    gains = 1.0 + rng.uniform(-1.0, 1.0, 25) * gain_spread
    offsets = rng.uniform(-1.0, 1.0, 25) * offsets_mT
    readings = np.empty((len(ee), 25))
    # The robot is where FK says plus a linear error about the pattern centre.
    true_ee = ee if fk_map is None else ee + (ee - ee.mean(axis=0)) @ fk_map.T
    for k, e in enumerate(true_ee):
        local = np.array([magnet[0] - e[0], magnet[1] - e[1], magnet[2]])
        bz = field.bz_mT(local, theta, phi, out=np.zeros(25))
        readings[k] = gains * bz + offsets + rng.normal(0.0, NOISE_MT, 25)
    return ee, readings, gains, offsets, magnet


def _fit(ee: np.ndarray, readings: np.ndarray, **options: object):  # type: ignore[no-untyped-def]
    return fit_array_calibration(CylinderModel(), SensorArray.grid(), ee, readings,
                                 CalibrationFitOptions(**options))  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_recovers_gains_offsets_and_pose(seed: int) -> None:
    ee, y, gains, offsets, magnet = _recording(seed)
    cal = _fit(ee, y)
    assert cal.flagged() == []
    err = cal.sensor_gain - gains
    assert np.sqrt(np.mean(err**2)) < 0.0005  # 0.05 %
    # The reported standard deviations describe the errors (not 10x off either way).
    z = err / cal.sensor_gain_sigma
    assert 0.3 < float(np.sqrt(np.mean(z**2))) < 3.0
    assert np.sqrt(np.mean((cal.offset_mT - offsets) ** 2)) < 0.005
    assert np.max(np.abs(cal.pose.position_mm - magnet)) < 0.05
    assert np.all(cal.pose_sigma[:3] < 0.05)
    assert cal.residual_rms_mT < 3 * NOISE_MT
    # Applying the calibration gives the true field back.
    truth = (y - offsets) / gains
    assert np.max(np.abs(cal.correct(y) - truth)) < 0.01
    assert np.max(np.abs(cal.gain_correction * (y - cal.offset_mT) - truth)) < 0.01


def test_fk_scale_and_rotation_error_is_fitted_not_put_in_the_gains() -> None:
    fk_map = np.array([[1.2e-3, -0.4e-3], [0.5e-3, 0.8e-3]])  # ~0.05 mm across the pattern
    ee, y, gains, _, _ = _recording(14, fk_map=fk_map)
    cal = _fit(ee, y)
    assert np.sqrt(np.mean((cal.sensor_gain - gains) ** 2)) < 0.0005
    assert np.allclose(cal.translation_map, fk_map, atol=4 * cal.translation_map_sigma.max()
                       + 1e-5)
    plain = _fit(ee, y, fit_translation_map=False)
    assert np.all(plain.translation_map == 0.0)
    # Without the map the same recording gives visibly worse gains.
    assert np.sqrt(np.mean((plain.sensor_gain - gains) ** 2)) > 2 * np.sqrt(
        np.mean((cal.sensor_gain - gains) ** 2))


def test_mean_gain_constraint_normalizes_gains_and_fits_the_moment() -> None:
    ee, y, gains, _, _ = _recording(21)
    fixed = _fit(ee, y)
    mean = _fit(ee, y, scale=ScaleConstraint.MEAN_GAIN)
    assert mean.sensor_gain.mean() == pytest.approx(1.0, abs=1e-12)
    truth = gains / gains.mean()
    assert np.sqrt(np.mean((mean.sensor_gain - truth) ** 2)) < 0.0005
    assert mean.moment_scale == pytest.approx(gains.mean(), abs=3 * mean.moment_scale_sigma
                                              + 1e-4)
    # Same fit, another parametrization: the products gain x moment agree.
    assert np.allclose(mean.sensor_gain * mean.moment_scale, fixed.sensor_gain, atol=1e-9)
    assert fixed.moment_scale == 1.0 and fixed.moment_scale_sigma == 0.0


def test_too_few_positions_is_an_error() -> None:
    ee, y, *_ = _recording(31, side=2)
    with pytest.raises(CalibrationFitError, match="4 array positions"):
        _fit(ee, y)


def test_positions_that_do_not_spread_are_an_error() -> None:
    ee, y, *_ = _recording(32, half_width_mm=1.0)
    with pytest.raises(CalibrationFitError, match="span"):
        _fit(ee, y)


def test_magnet_out_of_reach_is_an_error() -> None:
    ee, y, *_ = _recording(33, far=True)
    with pytest.raises(CalibrationFitError, match="out of the array's reach"):
        _fit(ee, y)


def test_dead_channel_is_flagged_and_left_out() -> None:
    ee, y, gains, _, _ = _recording(34)
    y[:, 7] = 0.0
    y[:3, 12] = np.nan  # a few missing readings are only left out
    cal = _fit(ee, y)
    assert cal.flags[7] is ChannelFlag.DEAD
    assert cal.flagged() == [7]
    ok = np.arange(25) != 7
    assert np.sqrt(np.mean((cal.sensor_gain[ok] - gains[ok]) ** 2)) < 0.0005
    assert cal.sensor_gain[7] == 1.0 and np.isnan(cal.sensor_gain_sigma[7])


def test_gain_far_off_and_noisy_channels_are_flagged() -> None:
    ee, y, gains, _, _ = _recording(35)
    y[:, 3] *= 0.7                      # a sensor at 70 % sensitivity
    rng = np.random.default_rng(0)
    y[:, 18] += rng.normal(0.0, 0.2, len(ee))  # an intermittent contact
    cal = _fit(ee, y)
    assert cal.flags[3] is ChannelFlag.GAIN_OFF
    assert cal.flags[18] is ChannelFlag.HIGH_RESIDUAL
    assert cal.sensor_gain[3] == pytest.approx(0.7 * gains[3], rel=0.002)
    ok = ~np.isin(np.arange(25), [3, 18])
    assert np.sqrt(np.mean((cal.sensor_gain[ok] - gains[ok]) ** 2)) < 0.0005


def test_too_many_broken_channels_is_an_error() -> None:
    ee, y, *_ = _recording(36)
    y[:, :8] = 0.0
    with pytest.raises(CalibrationFitError, match="8 channels look broken"):
        _fit(ee, y)


def test_pattern_is_a_serpentine_grid() -> None:
    p = grid_pattern((10.0, -5.0), 20.0, 3)
    assert p.shape == (9, 2)
    assert p[0].tolist() == [-10.0, -25.0] and p[3].tolist() == [30.0, -5.0]
    assert np.max(np.linalg.norm(np.diff(p, axis=0), axis=1)) == pytest.approx(20.0)
    with pytest.raises(ValueError):
        grid_pattern((0.0, 0.0), 0.0, 3)
