"""Benchmark of the LM pose estimator, against scipy's MINPACK LM on the same data.

``run_estimator_bench()`` is what ``plc bench`` calls; run this file to print it.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.field_model import FieldModel, FloatArray
from function_blocks.magnetics.lm_block import LmPoseEstimator
from function_blocks.magnetics.model_factory import ModelKind, make_field_model
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from function_blocks.magnetics.tracker import PoseTracker


def _stats_ms(samples_s: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_s) * 1000.0
    return {"p50": round(float(np.median(arr)), 4), "p99": round(float(np.percentile(arr, 99)), 4),
            "max": round(float(arr.max()), 4)}


def _trajectory(n: int) -> list[Pose]:
    """10 ms samples: a 10 mm circle at 45 +- 3 mm in 3 s (21 mm/s, the paper's
    intestine speed), axis swinging +-10 deg around theta 30 deg (the rotation test)."""
    out = []
    for k in range(n):
        a = 2.0 * math.pi * k / 300.0
        position = [10.0 * math.cos(a), 10.0 * math.sin(a), 45.0 + 3.0 * math.sin(2 * a)]
        out.append(Pose.from_angles(position, 30.0 + 10.0 * math.sin(a),
                                    10.0 * math.cos(a)))
    return out


def _scipy_solve(est: LmEstimator, y: FloatArray,
                 start: FloatArray) -> tuple[FloatArray, float, int]:
    """scipy least_squares(method='lm') over (x, y, z, theta, phi) with the analytic Jacobian."""

    def pose_of(p: FloatArray) -> Pose:
        return Pose.from_angles(p[:3], math.degrees(p[3]), math.degrees(p[4]))

    def residual(p: FloatArray) -> FloatArray:
        out: FloatArray = est.measurement.predict(pose_of(p)) - y
        return out

    def jacobian(p: FloatArray) -> FloatArray:
        pose = pose_of(p)
        _, jac = est.measurement.evaluate(pose)
        out = np.empty((jac.shape[0], 5))
        out[:, :3] = jac[:, :3]
        out[:, 3:5] = jac[:, 3:5] @ np.linalg.inv(pose.angle_jacobian())
        return out

    t0 = time.perf_counter()
    sol = least_squares(residual, start, jac=jacobian, method="lm", xtol=1e-10, ftol=1e-10)
    elapsed = time.perf_counter() - t0
    return np.asarray(sol.x), elapsed, int(sol.nfev)


def _bench_model(model: FieldModel, n_samples: int, noise_mT: float,
                 rng: np.random.Generator) -> dict[str, Any]:
    array = SensorArray.grid()
    est = LmEstimator(model, array)
    truth = _trajectory(n_samples)
    data = [est.measurement.predict(p) + rng.normal(0.0, noise_mT, array.n_readings)
            for p in truth]
    tracker = PoseTracker(est)
    tracker.step(data[0])  # cold start, not timed with the warm solves
    warm_s: list[float] = []
    iterations: list[int] = []
    errors: list[FloatArray] = []
    for y, p in zip(data, truth, strict=True):
        t0 = time.perf_counter()
        r = tracker.step(y)
        warm_s.append(time.perf_counter() - t0)
        iterations.append(r.iterations)
        errors.append(r.pose.position_mm - p.position_mm)
    cold_s = []
    slice_s: list[float] = []
    slices: list[int] = []
    budget = int(LmPoseEstimator.cold_start_evaluations_per_cycle.default)
    for y in data[:: max(1, n_samples // 10)]:
        t0 = time.perf_counter()
        est.solve(y)
        cold_s.append(time.perf_counter() - t0)
        # The same search as the block runs it in the cycle: a slice per cycle.
        search = est.cold_search(y)
        done = None
        while done is None:
            t0 = time.perf_counter()
            done = search.advance(budget)
            slice_s.append(time.perf_counter() - t0)
        slices.append(search.slices)
    # Baseline on the same samples, warm-started from its own previous solution.
    sp_s: list[float] = []
    sp_nfev: list[int] = []
    sp_err: list[FloatArray] = []
    first = truth[0]
    x = np.array([*first.position_mm, math.radians(first.theta_deg), math.radians(first.phi_deg)])
    for y, p in zip(data, truth, strict=True):
        x, elapsed, nfev = _scipy_solve(est, y, x)
        sp_s.append(elapsed)
        sp_nfev.append(nfev)
        sp_err.append(x[:3] - p.position_mm)
    return {
        "warm_solve_ms": _stats_ms(warm_s),
        "cold_start_ms": _stats_ms(cold_s),
        "cold_start_slice_ms": _stats_ms(slice_s),
        "cold_start_cycles_mean": round(float(np.mean(slices)), 2),
        "iterations_mean": round(float(np.mean(iterations)), 3),
        "rmse_mm": np.sqrt(np.mean(np.square(errors), axis=0)).round(5).tolist(),
        "scipy_lm": {
            "solve_ms": _stats_ms(sp_s),
            "nfev_mean": round(float(np.mean(sp_nfev)), 3),
            "rmse_mm": np.sqrt(np.mean(np.square(sp_err), axis=0)).round(5).tolist(),
        },
    }


def run_estimator_bench(n_samples: int = 300, noise_mT: float = 0.01,
                        seed: int = 0) -> dict[str, Any]:
    """Time and score the estimator on each field model.

    Parameters
    ----------
    n_samples
        Samples of the benchmark trajectory (10 ms apart, same-model data with white
        noise), solved warm-started in sequence.
    noise_mT
        White reading noise (mT rms).
    seed
        Noise seed.

    Returns
    -------
    dict
        Per model (``"dipole"``, ``"cylinder"``): ``warm_solve_ms`` and
        ``cold_start_ms`` ({p50, p99, max}), ``cold_start_slice_ms`` (each cycle's
        share of a cold start as the block spreads it, at its default budget) and
        ``cold_start_cycles_mean``, ``iterations_mean``, ``rmse_mm``
        [x, y, z], and ``scipy_lm`` with the same figures for
        ``scipy.optimize.least_squares(method="lm")`` (analytic Jacobian, warm start).
    """
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"n_samples": n_samples, "noise_mT": noise_mT, "n_sensors": 25}
    for kind in (ModelKind.DIPOLE, ModelKind.CYLINDER):
        out[kind.value] = _bench_model(make_field_model(kind), n_samples, noise_mT, rng)
    return out


if __name__ == "__main__":
    print(json.dumps(run_estimator_bench(), indent=2))
