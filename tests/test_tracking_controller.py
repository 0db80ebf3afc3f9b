"""Tracking controller: deadband with hysteresis, global position, latency pairing."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from function_blocks.tracking.controller import TrackingController
from function_blocks.tracking.delay_line import DelayLine
from runtime.function_block import CycleContext

DT = 0.01


class Driver:
    def __init__(self, **params: Any) -> None:
        self.block = TrackingController("trk", params)
        self.cycle = 0

    def step(self, n: int = 1, **inputs: Any) -> TrackingController:
        blk = self.block
        inputs.setdefault("estimate_ok", True)
        inputs.setdefault("enable", True)
        for key, value in inputs.items():
            setattr(blk, key, value)
        for _ in range(n):
            blk.call(CycleContext(now_s=self.cycle * DT, dt_s=DT, cycle=self.cycle))
            self.cycle += 1
        return blk


def test_global_position_is_fk_plus_offset_plus_mount() -> None:
    d = Driver(mount_x_mm=1.0, mount_y_mm=-2.0, mount_z_mm=5.0)
    blk = d.step(ee_x_mm=100.0, ee_y_mm=50.0, offset_x_mm=2.0, offset_y_mm=1.0,
                 offset_z_mm=40.0)
    assert (blk.magnet_x_mm, blk.magnet_y_mm, blk.magnet_z_mm) == (103.0, 49.0, 45.0)
    assert blk.offset_mm == pytest.approx(np.hypot(2.0, 1.0))


def test_deadband_with_hysteresis() -> None:
    d = Driver(deadband_mm=3.0, hysteresis_mm=1.5, lead_time_s=0.0)
    blk = d.step(ee_x_mm=0.0, ee_y_mm=0.0, offset_x_mm=2.9, offset_y_mm=0.0, offset_z_mm=40.0)
    assert not blk.tracking
    assert (blk.target_x_mm, blk.target_y_mm) == (0.0, 0.0)
    blk = d.step(30)
    assert not blk.tracking and blk.target_x_mm == 0.0
    # Beyond the deadband: move to put the array under the magnet.
    blk = d.step(offset_x_mm=3.2)
    assert blk.tracking
    assert blk.target_x_mm == pytest.approx(3.2)
    # The EE closes in: still tracking inside the deadband until below 1.5 mm.
    blk = d.step(30, ee_x_mm=1.4, offset_x_mm=1.8)
    assert blk.tracking and blk.target_x_mm == pytest.approx(3.2)
    blk = d.step(30, ee_x_mm=2.0, offset_x_mm=1.2)
    assert not blk.tracking
    assert blk.target_x_mm == pytest.approx(3.2)
    # Back within the deadband but above the settle threshold: stays idle.
    blk = d.step(30, offset_x_mm=2.5)
    assert not blk.tracking and blk.target_x_mm == pytest.approx(3.2)


def test_no_settling_while_magnet_moves() -> None:
    d = Driver(lead_time_s=0.0, settle_speed_mm_s=5.0)
    d.step(ee_x_mm=-4.5, ee_y_mm=0.0, offset_x_mm=4.0, offset_y_mm=0.0, offset_z_mm=40.0)
    assert d.block.tracking
    # The magnet moves at 50 mm/s; the EE follows 0.5 mm behind.
    for k in range(50):
        ee = 0.5 * k
        blk = d.step(ee_x_mm=ee, offset_x_mm=0.5)
        assert blk.tracking
    assert blk.magnet_vx_mm_s == pytest.approx(50.0, rel=0.05)


def test_lead_puts_target_ahead_of_moving_magnet() -> None:
    d = Driver(lead_time_s=0.1, velocity_filter_s=0.0)
    d.step(ee_x_mm=0.0, ee_y_mm=0.0, offset_x_mm=5.0, offset_y_mm=0.0, offset_z_mm=40.0)
    blk = d.step(offset_x_mm=5.5)
    assert blk.magnet_vx_mm_s == pytest.approx(50.0)
    assert blk.target_x_mm == pytest.approx(5.5 + 5.0)


def test_estimate_not_ok_holds_target() -> None:
    d = Driver(lead_time_s=0.0)
    blk = d.step(ee_x_mm=10.0, ee_y_mm=0.0, offset_x_mm=8.0, offset_y_mm=0.0, offset_z_mm=40.0)
    assert blk.target_x_mm == 18.0
    blk = d.step(5, estimate_ok=False, offset_x_mm=100.0, ee_x_mm=12.0)
    assert blk.target_x_mm == 18.0 and not blk.tracking
    assert blk.magnet_x_mm == 18.0
    blk = d.step(estimate_ok=True, offset_x_mm=float("nan"))
    assert blk.target_x_mm == 18.0


def test_disabled_target_follows_feedback() -> None:
    d = Driver()
    blk = d.step(enable=False, ee_x_mm=7.0, ee_y_mm=-3.0, offset_x_mm=20.0, offset_y_mm=0.0,
                 offset_z_mm=40.0)
    assert (blk.target_x_mm, blk.target_y_mm) == (7.0, -3.0)
    assert not blk.tracking
    assert blk.magnet_x_mm == 27.0


def test_latency_pairs_offset_with_ee_of_same_instant() -> None:
    d = Driver(sensor_latency_cycles=2, lead_time_s=0.0)
    # EE moves 1 mm per cycle; the offset belongs to the EE two cycles ago.
    for k in range(10):
        blk = d.step(ee_x_mm=float(k), ee_y_mm=0.0, offset_x_mm=5.0, offset_y_mm=0.0,
                     offset_z_mm=40.0)
    assert blk.magnet_x_mm == pytest.approx(9.0 - 2.0 + 5.0)


def test_delay_line() -> None:
    line = DelayLine(3, 2)
    out = [line.push([k, -k]).copy() for k in range(6)]
    assert [o[0] for o in out] == [0, 0, 0, 0, 1, 2]
    assert DelayLine(0, 1).push([4.0])[0] == 4.0
    with pytest.raises(ValueError, match="delay_cycles: expected >= 0, found -1"):
        DelayLine(-1, 2)


def test_steers_by_the_filtered_position_when_given() -> None:
    d = Driver(deadband_mm=3.0, lead_time_s=0.0)
    # The raw offset jumps 5 mm (noise far above the array); the filter says 1 mm: stay.
    blk = d.step(ee_x_mm=0.0, ee_y_mm=0.0, offset_x_mm=5.0, offset_y_mm=0.0, offset_z_mm=80.0,
                 filtered_x_mm=1.0, filtered_y_mm=0.0, filtered_valid=True)
    assert not blk.tracking
    assert blk.magnet_x_mm == 5.0  # the raw global estimate is still published
    # The filter moves beyond the deadband: the target is the filtered position.
    blk = d.step(filtered_x_mm=6.0, filtered_vx_mm_s=0.0)
    assert blk.tracking and blk.target_x_mm == pytest.approx(6.0)
