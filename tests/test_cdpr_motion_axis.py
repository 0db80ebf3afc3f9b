"""CDPR motion axis block on an explicit CycleContext, with an ideal plant."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from function_blocks.cdpr.axis_state import AxisState
from function_blocks.cdpr.kinematics import forward_kinematics, inverse_kinematics
from function_blocks.cdpr.motion_axis import CdprMotionAxis
from runtime.faults import Fault, Severity
from runtime.function_block import CycleContext

DT = 0.01


class Rig:
    """The axis plus drives that reach each target one cycle later."""

    def __init__(self, **params: Any) -> None:
        self.faults: list[Fault] = []
        self.axis = CdprMotionAxis("axis", params)
        self.actual = np.zeros(4, dtype=np.int32)
        self.enabled = np.zeros(4, dtype=bool)
        self.follow = True
        self.cycle = 0

    def step(self, n: int = 1, **inputs: Any) -> CdprMotionAxis:
        ax = self.axis
        for key, value in inputs.items():
            setattr(ax, key, value)
        for _ in range(n):
            ax.position_actual[:] = self.actual
            ax.operation_enabled[:] = self.enabled
            ctx = CycleContext(now_s=self.cycle * DT, dt_s=DT, cycle=self.cycle,
                               report=self.faults.append)
            ax.call(ctx)
            self.cycle += 1
            # The drives follow only what they are told while enabled.
            self.enabled &= ax.drive_enable
            if self.follow and np.all(self.enabled):
                self.actual = ax.target_position.copy()
        return ax

    def enable(self) -> None:
        self.step(enable=True)
        self.enabled[:] = True
        self.step()
        assert self.axis.state == AxisState.READY


def test_enabling_sequence_and_move() -> None:
    rig = Rig(max_speed_mm_s=100.0, max_accel_mm_s2=1000.0)
    ax = rig.step()
    assert ax.state == AxisState.DISABLED and not ax.drive_enable.any()
    rig.actual[:] = [10, -20, 30, -40]
    ax = rig.step(enable=True)
    assert ax.state == AxisState.ENABLING
    assert ax.drive_enable.all()
    assert ax.target_position.tolist() == [10, -20, 30, -40]
    rig.enabled[:3] = True
    ax = rig.step(5)
    assert ax.state == AxisState.ENABLING  # never commands with only three drives
    assert ax.target_position.tolist() == [10, -20, 30, -40]
    rig.enabled[:] = True
    ax = rig.step()
    assert ax.state == AxisState.READY
    assert np.abs(ax.target_position - rig.actual).max() <= 1
    ax = rig.step(target_x_mm=50.0, target_y_mm=-30.0)
    assert ax.state == AxisState.MOVING and not ax.in_position
    rig.step(150)
    assert ax.state == AxisState.READY and ax.in_position
    assert (ax.cmd_x_mm, ax.cmd_y_mm) == (50.0, -30.0)
    assert ax.ee_x_mm == pytest.approx(50.0, abs=0.01)
    assert ax.ee_y_mm == pytest.approx(-30.0, abs=0.01)
    geom = ax.geometry
    assert ax.cable_length_mm == pytest.approx(inverse_kinematics(geom, [50.0, -30.0]))
    assert ax.target_position == pytest.approx(
        geom.lengths_to_counts(inverse_kinematics(geom, [50.0, -30.0])), abs=0.5)
    assert ax.following_error_mm < 0.01
    assert not rig.faults


def test_disable_stops_then_releases_drives() -> None:
    rig = Rig()
    rig.enable()
    rig.step(20, target_x_mm=200.0)
    ax = rig.step(enable=False)
    assert ax.state == AxisState.STOPPING and ax.drive_enable.all()
    rig.step(30)
    assert ax.state == AxisState.DISABLED and not ax.drive_enable.any()


def test_target_outside_workspace_is_clamped_and_warned_once() -> None:
    rig = Rig()
    rig.enable()
    ax = rig.step(target_x_mm=600.0, target_y_mm=10.0)
    assert ax.target_clamped
    rig.step(10, target_x_mm=700.0)
    warnings = [f for f in rig.faults if f.code == "target_unreachable"]
    assert len(warnings) == 1 and warnings[0].severity is Severity.WARNING
    rig.step(600)
    assert ax.cmd_x_mm == pytest.approx(331.5)
    assert ax.cmd_y_mm == pytest.approx(10.0)
    assert ax.state == AxisState.READY
    rig.step(5, target_x_mm=0.0, target_y_mm=0.0)
    assert not ax.target_clamped
    rig.step(target_x_mm=-900.0)
    assert len([f for f in rig.faults if f.code == "target_unreachable"]) == 2


def test_following_error_faults() -> None:
    rig = Rig(following_error_limit_mm=2.0, max_speed_mm_s=100.0)
    rig.enable()
    rig.follow = False  # drives stuck
    ax = rig.step(100, target_x_mm=100.0)
    assert ax.state == AxisState.ERROR and ax.error
    assert not ax.drive_enable.any()
    errors = [f for f in rig.faults if f.code == "following_error"]
    assert len(errors) == 1 and errors[0].severity is Severity.ERROR
    assert ax.following_error_mm > 2.0
    # Leave ERROR by dropping enable; then enable again from where the EE is.
    rig.follow = True
    ax = rig.step(enable=False)
    assert ax.state == AxisState.DISABLED
    rig.enable()
    assert ax.cmd_x_mm == pytest.approx(0.0, abs=0.01)


def test_following_error_is_zero_with_one_cycle_plant_at_full_speed() -> None:
    rig = Rig(following_error_limit_mm=0.05, max_speed_mm_s=200.0, max_accel_mm_s2=5000.0)
    rig.enable()
    worst = 0.0
    for _ in range(300):
        worst = max(worst, rig.step(target_x_mm=300.0, target_y_mm=-200.0).following_error_mm)
    assert rig.axis.state == AxisState.READY
    assert worst < 0.01


def test_quick_stop_decelerates_at_max_accel_and_holds() -> None:
    rig = Rig(max_speed_mm_s=100.0, max_accel_mm_s2=500.0)
    rig.enable()
    rig.step(50, target_x_mm=300.0)
    ax = rig.axis
    assert ax.state == AxisState.MOVING
    xs = [ax.cmd_x_mm]
    for _ in range(25):
        xs.append(rig.step(quick_stop=True).cmd_x_mm)
    v = np.diff(xs) / DT
    assert v[0] == pytest.approx(95.0)
    assert np.diff(v[:20]) == pytest.approx(np.full(19, -5.0))
    assert ax.state == AxisState.STOPPING and ax.drive_enable.all()
    held = ax.cmd_x_mm
    rig.step(10)
    assert ax.cmd_x_mm == held
    rig.step(400, quick_stop=False)
    assert ax.state == AxisState.READY and ax.cmd_x_mm == 300.0


def test_drive_lost_and_drive_fault() -> None:
    rig = Rig()
    rig.enable()
    rig.enabled[2] = False
    ax = rig.step()
    assert ax.state == AxisState.ERROR
    assert [f.code for f in rig.faults] == ["drive_lost"]
    assert np.all(ax.target_position == rig.actual)
    rig2 = Rig()
    rig2.axis.drive_fault[1] = True
    ax2 = rig2.step(enable=True)
    assert ax2.state == AxisState.ERROR and not ax2.drive_enable.any()
    rig2.axis.drive_fault[1] = False
    assert rig2.step().state == AxisState.ERROR  # still enabled: stays until enable drops
    assert rig2.step(enable=False).state == AxisState.DISABLED


def test_enable_timeout() -> None:
    rig = Rig(enable_timeout_s=0.5)
    ax = rig.step(40, enable=True)
    assert ax.state == AxisState.ENABLING
    rig.step(20)
    assert ax.state == AxisState.ERROR
    assert rig.faults[-1].code == "enable_timeout"


def test_home_takes_current_counts_as_home_pose() -> None:
    rig = Rig(home_x_mm=10.0, home_y_mm=20.0)
    geom = rig.axis.geometry
    # Drives power up with arbitrary counts while the EE really is at home.
    rig.actual[:] = [1000, 2000, -3000, 4000]
    ax = rig.step()
    assert ax.ee_x_mm != pytest.approx(10.0, abs=1.0)
    ax = rig.step(home=True)
    assert (ax.ee_x_mm, ax.ee_y_mm) == pytest.approx((10.0, 20.0), abs=1e-9)
    rig.step(home=False)
    rig.enable()
    rig.step(200, target_x_mm=60.0, target_y_mm=20.0)
    expected = geom.lengths_to_counts(inverse_kinematics(geom, [60.0, 20.0]))
    assert ax.target_position - np.array([1000, 2000, -3000, 4000]) == pytest.approx(
        expected, abs=0.5)
    lengths = geom.counts_to_lengths(ax.target_position - np.array([1000, 2000, -3000, 4000]))
    assert forward_kinematics(geom, lengths) == pytest.approx([60.0, 20.0], abs=0.01)


def test_home_refused_while_moving() -> None:
    rig = Rig()
    rig.enable()
    rig.step(5, target_x_mm=100.0)
    rig.step(home=True)
    assert rig.faults[-1].code == "home_refused"


def test_nan_target_holds() -> None:
    rig = Rig()
    rig.enable()
    ax = rig.step(target_x_mm=float("nan"))
    assert rig.faults[-1].code == "target_invalid"
    rig.step(10)
    assert ax.state == AxisState.READY and len(rig.faults) == 1


def test_bad_geometry_param_is_refused() -> None:
    with pytest.raises(ValueError, match="outside the workspace"):
        CdprMotionAxis("axis", {"home_x_mm": 395.0})
    with pytest.raises(ValueError, match=r"expected an array of shape \(4, 2\)"):
        CdprMotionAxis("axis", {"anchors_mm": [[0, 0]]})
    axis = CdprMotionAxis("axis")
    with pytest.raises(ValueError, match="leaves no workspace"):
        axis.set_param("workspace_margin_mm", 1000.0)
    assert axis.workspace_margin_mm == 50.0
    axis.set_param("max_cable_length_mm", 700.0)
    assert axis.geometry.max_cable_length_mm == 700.0


def test_enabling_holds_the_pose_until_the_target_changes() -> None:
    rig = Rig()
    geom = rig.axis.geometry
    rig.actual[:] = np.rint(geom.lengths_to_counts(inverse_kinematics(geom, [40.0, 25.0])))
    rig.step(target_x_mm=-100.0, target_y_mm=0.0)
    rig.enable()
    ax = rig.step(50)
    assert ax.state == AxisState.READY
    assert (ax.cmd_x_mm, ax.cmd_y_mm) == pytest.approx((40.0, 25.0), abs=0.01)
    rig.step(300, target_x_mm=-100.0, target_y_mm=1.0)
    assert (ax.cmd_x_mm, ax.cmd_y_mm) == (-100.0, 1.0)


def test_winding_sign_must_be_plus_or_minus_one() -> None:
    with pytest.raises(ValueError, match="winding_sign: expected"):
        CdprMotionAxis("axis", {"winding_sign": 0.5})
    axis = CdprMotionAxis("axis", {"winding_sign": -1.0})
    assert axis.geometry.counts_per_mm[0] < 0
