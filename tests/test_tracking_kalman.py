"""The Kalman filter of the global magnet position, on explicit cycles."""

from __future__ import annotations

import math

import numpy as np

from function_blocks.tracking.kalman import MagnetKalman
from runtime.faults import Fault
from runtime.function_block import CycleContext


def _run(block: MagnetKalman, xs: np.ndarray, sigma: float, faults: list[Fault]) -> np.ndarray:
    out = []
    for k, x in enumerate(xs):
        block.x_mm, block.y_mm, block.z_mm = float(x), 0.0, 50.0
        block.sigma_x_mm = block.sigma_y_mm = block.sigma_z_mm = sigma
        block.ok = True
        block.call(CycleContext(k * 0.01, 0.01, k, faults.append))
        out.append(block.fx_mm)
    return np.array(out)


def test_static_magnet_is_averaged_by_its_sigma() -> None:
    rng = np.random.default_rng(0)
    noisy = rng.normal(10.0, 3.0, 2000)
    block = MagnetKalman("kf", {"accel_noise_mm_s2": 20.0, "extra_sigma_mm": 0.0})
    est = _run(block, noisy, 3.0, [])
    rms = math.sqrt(float(np.mean((est[500:] - 10.0) ** 2)))
    assert rms < 1.0  # the raw samples are 3 mm rms
    # ... and the filter knows its own uncertainty (per axis: planar sigma / sqrt 2).
    assert block.valid
    assert abs(rms - block.fsigma_xy_mm / math.sqrt(2.0)) < 0.3 * rms


def test_constant_velocity_passes_without_lag() -> None:
    t = np.arange(1000) * 0.01
    truth = 50.0 * t  # 50 mm/s
    block = MagnetKalman("kf", {"accel_noise_mm_s2": 20.0})
    est = _run(block, truth, 0.1, [])
    assert abs(est[-1] - truth[-1]) < 0.05
    assert abs(block.vx_mm_s - 50.0) < 0.5


def test_a_jump_restarts_the_track() -> None:
    xs = np.concatenate([np.zeros(100), np.full(10, 80.0)])
    faults: list[Fault] = []
    block = MagnetKalman("kf", {"accel_noise_mm_s2": 20.0})
    est = _run(block, xs, 0.1, faults)
    assert est[-1] == 80.0 or abs(est[-1] - 80.0) < 0.5
    assert [f.code for f in faults] == ["track_jump"]


def test_invalid_samples_only_predict() -> None:
    block = MagnetKalman("kf", {})
    _run(block, np.full(50, 5.0), 0.1, [])
    block.ok = False
    block.x_mm = 999.0
    block.call(CycleContext(0.5, 0.01, 50))
    assert abs(block.fx_mm - 5.0) < 0.1


def test_axis_is_filtered_on_the_unit_vector() -> None:
    rng = np.random.default_rng(1)
    block = MagnetKalman("kf", {"axis_sigma_deg": 1.0})
    raw_err, filt_err = [], []
    for k in range(1000):
        theta, phi = 30.0 + rng.normal(0.0, 1.0), 40.0 + rng.normal(0.0, 2.0)
        block.x_mm = block.y_mm = 0.0
        block.z_mm = 40.0
        block.sigma_x_mm = block.sigma_y_mm = block.sigma_z_mm = 0.1
        block.theta_deg, block.phi_deg, block.ok = theta, phi, True
        block.call(CycleContext(k * 0.01, 0.01, k))
        if k >= 300:
            raw_err.append((theta - 30.0, phi - 40.0))
            filt_err.append((block.ftheta_deg - 30.0, block.fphi_deg - 40.0))
    raw = np.sqrt(np.mean(np.square(raw_err), axis=0))
    filt = np.sqrt(np.mean(np.square(filt_err), axis=0))
    assert (filt < 0.5 * raw).all()


def test_axis_along_z_stays_well_defined() -> None:
    block = MagnetKalman("kf", {})
    for k in range(50):
        block.x_mm = block.y_mm = 0.0
        block.z_mm = 40.0
        block.sigma_x_mm = block.sigma_y_mm = block.sigma_z_mm = 0.1
        block.theta_deg, block.phi_deg, block.ok = 0.0, 137.0 * k, True  # phi meaningless
        block.call(CycleContext(k * 0.01, 0.01, k))
    assert block.ftheta_deg < 1e-6
