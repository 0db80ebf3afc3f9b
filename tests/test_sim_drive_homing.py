"""Homing mode (CiA 402 mode 6) of the simulated drive model, without a bus: the
methods, the statusword bits 10/12/13, the home offset, an interrupt, the errors."""

from __future__ import annotations

import itertools

import pytest

from runtime.drivers.cia402.state import Cia402State
from tools.sim.drive_homing import HOMING_MODE, HomeSwitch, HomingParameters, HomingPhase
from tools.sim.drive_model import CSP_MODE, Cia402DriveModel

DT_S = 0.01
ENABLE, START = 0x000F, 0x001F
TARGET_REACHED, ATTAINED, ERROR = 1 << 10, 1 << 12, 1 << 13
BITS = TARGET_REACHED | ATTAINED | ERROR


def enabled_drive(position: float, edge: float | None, method: int,
                  offset: int = 0) -> Cia402DriveModel:
    switch = None if edge is None else HomeSwitch(edge)
    drive = Cia402DriveModel(position_counts=position, home_switch=switch)
    drive.homing.parameters = HomingParameters(
        method=method, switch_speed_counts_s=40_000.0, zero_speed_counts_s=2_000.0,
        acceleration_counts_s2=400_000.0, home_offset_counts=offset)
    drive.advance(DT_S)  # self-test done: SWITCH ON DISABLED
    for word in (0x0006, 0x0007, ENABLE):
        drive.apply_controlword(word)
        drive.advance(DT_S)
    assert drive.state is Cia402State.OPERATION_ENABLED
    drive.set_mode(HOMING_MODE)
    assert drive.mode_display == HOMING_MODE
    return drive


def run_until_done(drive: Cia402DriveModel, limit: int = 2000) -> list[float]:
    """Periods until bit 10 (at rest, attained or error); the velocities passed."""
    velocities = []
    for _ in range(limit):
        drive.advance(DT_S)
        velocities.append(drive.velocity_counts_s)
        if drive.statusword() & TARGET_REACHED:
            return velocities
    raise AssertionError("homing did not end")


def test_not_started_reads_target_reached_only() -> None:
    drive = enabled_drive(0.0, 10_000.0, 19)
    assert drive.statusword() & BITS == TARGET_REACHED


@pytest.mark.parametrize(("start", "method", "first_direction"), [
    (0.0, 19, 1.0),        # switch inactive: search positive, home going negative
    (30_000.0, 19, -1.0),  # switch active: straight to the edge, negative
    (30_000.0, 20, -1.0),  # switch active: search negative, home going positive
    (0.0, 20, 1.0),        # switch inactive: straight to the edge, positive
])
def test_switch_methods_home_on_the_edge_with_the_offset(start: float, method: int,
                                                         first_direction: float) -> None:
    edge, offset = 10_000.0, 500
    drive = enabled_drive(start, edge, method, offset)
    drive.apply_controlword(START)
    drive.advance(DT_S)
    assert drive.statusword() & BITS == 0  # in progress
    assert (drive.position_counts - start) * first_direction > 0
    velocities = run_until_done(drive)
    assert drive.statusword() & BITS == ATTAINED | TARGET_REACHED
    assert drive.homing.phase is HomingPhase.ATTAINED
    # The edge now reads the home offset: the drive stands just past it, in the
    # direction of the method, by no more than the stop from the zero speed.
    assert drive.homing.switch is not None
    assert drive.homing.switch.edge_counts == offset
    past = drive.position_counts - offset
    direction = -1.0 if method == 19 else 1.0
    assert 0.0 <= past * direction <= 2_000.0 ** 2 / (2 * 400_000.0) + 2_000.0 * DT_S
    # The motor ran within the homing speeds and acceleration (the coordinates jumped
    # at the home, the motor did not).
    assert max(abs(v) for v in velocities) <= 40_000.0
    steps = [abs(b - a) for a, b in itertools.pairwise(velocities)]
    assert max(steps) <= 400_000.0 * DT_S + 1e-6
    assert velocities[-1] == 0.0


def test_current_position_method_homes_at_once() -> None:
    drive = enabled_drive(1234.0, None, 37, offset=-50)
    drive.apply_controlword(START)
    assert drive.position_actual_counts == -50
    assert drive.statusword() & BITS == ATTAINED | TARGET_REACHED


@pytest.mark.parametrize(("method", "edge"), [(1, 10_000.0), (19, None), (20, None)])
def test_an_unsupported_method_or_no_switch_is_a_homing_error(method: int,
                                                              edge: float | None) -> None:
    drive = enabled_drive(0.0, edge, method)
    drive.apply_controlword(START)
    drive.advance(DT_S)
    assert drive.statusword() & BITS == ERROR | TARGET_REACHED
    assert drive.position_counts == 0.0


def test_bit_4_falling_interrupts_the_homing() -> None:
    drive = enabled_drive(0.0, 100_000.0, 19)
    drive.apply_controlword(START)
    for _ in range(20):
        drive.advance(DT_S)
    assert drive.velocity_counts_s > 0.0
    drive.apply_controlword(ENABLE)
    run_until_done(drive)
    assert drive.statusword() & BITS == TARGET_REACHED  # interrupted: not attained
    assert drive.velocity_counts_s == 0.0


def test_back_to_csp_the_drive_holds_where_homing_left_it() -> None:
    drive = enabled_drive(0.0, 10_000.0, 20, offset=0)
    drive.apply_controlword(START)
    run_until_done(drive)
    stood = drive.position_counts
    drive.apply_controlword(ENABLE)
    drive.set_mode(CSP_MODE)
    for _ in range(5):
        drive.advance(DT_S)
    assert drive.position_counts == stood
