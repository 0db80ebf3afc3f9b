"""Closed loop without fieldbus: tracking controller -> motion axis -> ideal drives.

The drives reach each CSP target one cycle later; the "estimator" returns the true
magnet offset in the array frame (plus seeded noise); the magnet moves at 50 mm/s.
"""

from __future__ import annotations

import math

import numpy as np

from function_blocks.cdpr.axis_state import AxisState
from function_blocks.cdpr.kinematics import forward_kinematics
from function_blocks.cdpr.motion_axis import CdprMotionAxis
from function_blocks.tracking.controller import TrackingController
from runtime.faults import Fault
from runtime.function_block import CycleContext

DT = 0.01


def _magnet_path(t_s: float, speed_mm_s: float) -> np.ndarray:
    """Rest for 0.5 s, then a circle of radius 80 mm through the origin at constant speed."""
    radius = 80.0
    s = max(t_s - 0.5, 0.0) * speed_mm_s
    phase = s / radius
    return np.array([radius * math.cos(phase) - radius, radius * math.sin(phase)])


def _run(
    lead_time_s: float, noise_mm: float, seconds: float = 8.0
) -> tuple[float, float, list[Fault]]:
    faults: list[Fault] = []
    axis = CdprMotionAxis("axis", {"max_speed_mm_s": 150.0, "max_accel_mm_s2": 1500.0})
    trk = TrackingController("trk", {"lead_time_s": lead_time_s})
    geom = axis.geometry
    actual = np.zeros(4, dtype=np.int32)
    rng = np.random.default_rng(7)
    errors = []
    for k in range(int(seconds / DT)):
        t = k * DT
        ctx = CycleContext(now_s=t, dt_s=DT, cycle=k, report=faults.append)
        magnet = _magnet_path(t, 50.0)
        ee_true = forward_kinematics(geom, geom.counts_to_lengths(actual))
        offset = magnet - ee_true + rng.normal(0.0, noise_mm, 2)
        # Axis first (fresh feedback, last cycle's target), then tracking, so that the
        # offset and the EE position pair up from the same instant.
        axis.position_actual[:] = actual
        axis.operation_enabled[:] = k >= 2
        axis.enable = True
        axis.target_x_mm, axis.target_y_mm = trk.target_x_mm, trk.target_y_mm
        axis.call(ctx)
        trk.offset_x_mm, trk.offset_y_mm, trk.offset_z_mm = offset[0], offset[1], 40.0
        trk.estimate_ok = True
        trk.enable = True
        trk.ee_x_mm, trk.ee_y_mm = axis.ee_x_mm, axis.ee_y_mm
        trk.call(ctx)
        actual = axis.target_position.copy()
        if t > 1.5:
            errors.append(float(np.hypot(*(magnet - ee_true))))
            # Global estimate = FK(EE) + offset: the truth up to the estimator noise.
            estimate = np.array([trk.magnet_x_mm, trk.magnet_y_mm])
            assert np.all(np.abs(estimate - magnet) <= 5.0 * noise_mm + 0.01)
    assert axis.state in (AxisState.MOVING, AxisState.READY)
    err = np.array(errors)
    return float(err.max()), float(np.sqrt(np.mean(err**2))), faults


def test_tracks_50_mm_s_within_a_few_mm() -> None:
    worst, rms, faults = _run(lead_time_s=0.03, noise_mm=0.3)
    assert not faults
    assert worst < 3.0
    assert rms < 1.5


def test_lead_reduces_lag() -> None:
    worst_lag, rms_lag, _ = _run(lead_time_s=0.0, noise_mm=0.0, seconds=4.0)
    worst_lead, rms_lead, _ = _run(lead_time_s=0.03, noise_mm=0.0, seconds=4.0)
    assert rms_lead < 0.5 * rms_lag
    assert worst_lag < 4.0 and worst_lead < 1.0
