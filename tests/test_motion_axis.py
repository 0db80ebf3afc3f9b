"""The PLCopen axis on an ideal drive: power, moves, aborts, errors, reset, homing."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from motion_rig import DT_S, AxisRig, make_rig, powered_rig
from test_motion_state_diagram import COLUMNS, EXPECTED

from runtime.motion.command import CommandStatus, MotionCommand
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisEvent, AxisState

S = AxisState
CPU = 1000.0
QUANTUM_V = 2.0 / CPU / DT_S
"""How far whole counts can move a velocity from set-point differences (units/s)."""


def velocities(counts: list[int]) -> list[float]:
    """Set-point velocities (units/s) between consecutive cycles."""
    return [(b - a) / CPU / DT_S for a, b in itertools.pairwise(counts)]


def test_power_on_keeps_the_drive_where_it_stands() -> None:
    rig = make_rig(start_counts=12345)
    assert rig.axis.state is S.DISABLED
    rig.axis.request_power(True)
    rig.cycle()
    assert rig.drive.roles.enable.value is True
    assert rig.axis.state is S.DISABLED  # the drive answers next cycle
    rig.cycle()
    assert rig.axis.state is S.STANDSTILL
    assert rig.axis.actual_position == pytest.approx(12.345)
    rig.cycle(5)
    assert set(rig.setpoints) == {12345}


def test_move_absolute_lands_on_the_target_count_within_the_limits() -> None:
    rig = powered_rig()
    command = rig.axis.move_absolute(123.4567, 80.0)
    assert rig.axis.state is S.DISCRETE_MOTION
    start = len(rig.setpoints)
    rig.until(lambda: not command.busy)
    assert command.status is CommandStatus.DONE
    assert rig.axis.state is S.STANDSTILL
    counts = rig.setpoints[start - 1:]
    assert counts[-1] == 123457  # round(123.4567 * 1000): exactly, no creep
    # Done within one cycle of the set-point reaching the target count.
    assert counts[-3] != counts[-1]
    v = velocities(counts)
    assert max(abs(x) for x in v) <= 80.0 * 1.01 + QUANTUM_V
    a = [(y - x) / DT_S for x, y in itertools.pairwise(v)]
    assert max(abs(x) for x in a) <= 1000.0 * 1.02 + QUANTUM_V / DT_S


def test_a_new_move_aborts_the_running_one_without_a_velocity_step() -> None:
    rig = powered_rig()
    first = rig.axis.move_absolute(200.0, 100.0)
    rig.cycle(30)
    assert rig.axis.setpoint.velocity > 50.0
    second = rig.axis.move_absolute(-50.0, 100.0)
    assert first.status is CommandStatus.ABORTED
    assert second.busy and second.active
    start = len(rig.setpoints) - 3
    rig.until(lambda: not second.busy)
    v = velocities(rig.setpoints[start:])
    steps = [abs(y - x) for x, y in itertools.pairwise(v)]
    assert max(steps) <= 1000.0 * DT_S * 1.02 + QUANTUM_V
    assert rig.setpoints[-1] == -50000


def test_move_relative_and_additive() -> None:
    rig = powered_rig(start_counts=10000)
    command = rig.axis.move_relative(5.0, 50.0)
    rig.until(lambda: not command.busy)
    assert rig.setpoints[-1] == 15000
    first = rig.axis.move_absolute(50.0, 50.0)
    rig.cycle(3)
    additive = rig.axis.move_additive(10.0, 50.0)  # onto the running move's target
    assert first.status is CommandStatus.ABORTED
    rig.until(lambda: not additive.busy)
    assert rig.setpoints[-1] == 60000
    relative = rig.axis.move_relative(-60.0, 50.0)
    rig.until(lambda: not relative.busy)
    assert rig.setpoints[-1] == 0


def test_velocity_move_then_halt() -> None:
    rig = powered_rig()
    run = rig.axis.move_velocity(40.0, 3)  # negative
    assert rig.axis.state is S.CONTINUOUS_MOTION
    rig.until(lambda: run.in_velocity)
    assert rig.axis.setpoint.velocity == -40.0
    rig.cycle(5)
    assert velocities(rig.setpoints[-3:]) == pytest.approx([-40.0, -40.0], abs=QUANTUM_V)
    halt = rig.axis.halt()
    assert run.status is CommandStatus.ABORTED
    assert rig.axis.state is S.DISCRETE_MOTION
    rig.until(lambda: not halt.busy)
    assert halt.status is CommandStatus.DONE
    assert rig.axis.state is S.STANDSTILL
    assert rig.axis.setpoint.velocity == 0.0


def test_stop_holds_the_axis_in_stopping_until_released() -> None:
    rig = powered_rig()
    rig.axis.move_velocity(50.0, 1)
    rig.cycle(20)
    stop = rig.axis.stop()
    rig.until(lambda: stop.status is CommandStatus.DONE)
    rig.cycle(3)
    assert rig.axis.state is S.STOPPING
    refused = rig.axis.move_absolute(0.0, 10.0)
    assert refused.error_id is McErrorId.STATE_REFUSED
    rig.axis.release_stop(stop)
    rig.cycle()
    assert rig.axis.state is S.STANDSTILL


def test_drive_fault_during_a_move_is_error_stop_in_the_same_cycle() -> None:
    rig = powered_rig()
    move = rig.axis.move_absolute(300.0, 100.0)
    rig.cycle(20)
    rig.drive.faulted = True
    rig.drive.enabled = False
    rig.cycle()
    assert rig.axis.state is S.ERROR_STOP
    assert rig.axis.error_id is McErrorId.DRIVE_FAULT
    assert move.status is CommandStatus.ERROR and move.error_id is McErrorId.DRIVE_FAULT
    # The set-point follows the drive: the target sent is the actual position.
    assert rig.setpoints[-1] == rig.drive.counts


def test_lost_drive_and_disabled_drive_are_errors() -> None:
    rig = powered_rig()
    rig.drive.lost = True
    rig.cycle()
    assert rig.axis.state is S.ERROR_STOP
    assert rig.axis.error_id is McErrorId.DRIVE_NOT_READY
    rig = powered_rig()
    rig.axis.move_velocity(10.0, 1)
    rig.cycle(3)
    rig.drive.enabled = False
    rig.drive.latch()  # the drive drops out of Operation enabled on its own
    rig.axis.cycle(rig.cycles, DT_S)
    assert rig.axis.error_id is McErrorId.DRIVE_DISABLED


def test_following_error_stops_the_set_point_at_the_deceleration() -> None:
    rig = powered_rig()
    rig.axis.move_velocity(100.0, 1)
    rig.cycle(30)
    rig.drive.frozen = True
    # 100 units/s, window 2 units: the error passes the window within three cycles.
    rig.until(lambda: rig.axis.state is S.ERROR_STOP, limit=4)
    assert rig.axis.error_id is McErrorId.FOLLOWING_ERROR
    start = len(rig.setpoints) - 2
    rig.cycle(40)
    v = velocities(rig.setpoints[start:])
    assert abs(v[0]) > 90.0 and v[-1] == 0.0
    steps = [abs(y - x) for x, y in itertools.pairwise(v)]
    assert max(steps) <= 1000.0 * DT_S * 1.02 + QUANTUM_V


def test_the_drives_own_following_error_bit_is_error_stop_with_a_ramp() -> None:
    rig = powered_rig()
    rig.axis.move_velocity(100.0, 1)
    rig.cycle(30)
    # The drive sets statusword bit 13 (csp: following error) and still follows.
    rig.drive.roles.statusword.value = 0x2027
    rig.cycle()
    assert rig.axis.state is S.ERROR_STOP
    assert rig.axis.error_id is McErrorId.FOLLOWING_ERROR
    start = len(rig.setpoints) - 2
    rig.cycle(40)
    v = velocities(rig.setpoints[start:])
    assert abs(v[0]) > 90.0 and v[-1] == 0.0
    steps = [abs(y - x) for x, y in itertools.pairwise(v)]
    assert max(steps) <= 1000.0 * DT_S * 1.02 + QUANTUM_V


def test_velocity_move_stops_on_the_software_limit() -> None:
    rig = powered_rig(position_max=30.0)
    run = rig.axis.move_velocity(100.0, 1)
    rig.until(lambda: rig.axis.state is S.ERROR_STOP)
    assert rig.axis.error_id is McErrorId.SOFTWARE_LIMIT
    assert run.status is CommandStatus.ERROR
    rig.cycle(50)
    assert rig.axis.setpoint.velocity == 0.0
    assert max(rig.setpoints) <= 30000
    # It began to stop in the last cycle whose stop stayed inside: within one cycle's
    # travel (1 unit) of the limit, not far before.
    assert max(rig.setpoints) >= 29000


def test_targets_outside_the_software_limits_are_refused() -> None:
    rig = powered_rig()
    command = rig.axis.move_absolute(500.5, 10.0)
    assert command.error_id is McErrorId.TARGET_OUTSIDE_LIMITS
    assert rig.axis.state is S.STANDSTILL
    # Without software limits the drive's DINT position range still bounds a target.
    rig = powered_rig(position_min=float("-inf"), position_max=float("inf"))
    for target in (2.2e6, -2.2e6, 1e308):
        command = rig.axis.move_absolute(target, 10.0)
        assert command.error_id is McErrorId.TARGET_OUTSIDE_LIMITS, target
    assert rig.axis.move_absolute(2.1e6, 10.0).busy


@pytest.mark.parametrize("position", [1e308, float("inf"), float("nan"), 5e12])
def test_coordinates_out_of_reach_are_refused(position: float) -> None:
    rig = powered_rig()
    for command in (rig.axis.set_position(position), rig.axis.home(position)):
        assert command.error_id is McErrorId.INVALID_PARAMETER
    rig.cycle()
    assert rig.axis.actual_position == 0.0


@pytest.mark.parametrize("call", [
    lambda r: r.axis.move_absolute(1.0, 0.0),
    lambda r: r.axis.move_absolute(1.0, 10.0, -1.0),
    lambda r: r.axis.move_absolute(float("nan"), 10.0),
    lambda r: r.axis.move_velocity(-1.0, 1),
    lambda r: r.axis.move_velocity(1.0, 2),
    lambda r: r.axis.halt(float("inf")),
])
def test_invalid_parameters_are_refused(call: Callable[[AxisRig], MotionCommand]) -> None:
    rig = powered_rig()
    command = call(rig)
    assert command.status is CommandStatus.ERROR
    assert command.error_id is McErrorId.INVALID_PARAMETER
    assert rig.axis.state is S.STANDSTILL


def test_reset_leaves_error_stop_after_a_fault_reset() -> None:
    rig = powered_rig()
    rig.drive.faulted = True
    rig.cycle()
    assert rig.axis.state is S.ERROR_STOP
    reset = rig.axis.reset()
    rig.cycle()
    assert rig.drive.faulted is False  # the rising edge of fault_reset reached it
    rig.until(lambda: rig.axis.state is S.STANDSTILL, limit=5)
    assert reset.status is CommandStatus.DONE
    assert rig.axis.error_id is McErrorId.NONE
    assert rig.drive.roles.fault_reset.value is False


def test_reset_fails_when_the_drive_stays_faulted() -> None:
    rig = powered_rig(reset_timeout_s=0.05)
    rig.drive.faulted = True
    rig.drive.stuck = True
    rig.cycle()
    reset = rig.axis.reset()
    rig.cycle(10)
    assert reset.error_id is McErrorId.RESET_FAILED
    assert rig.axis.state is S.ERROR_STOP


def test_set_position_and_home_shift_the_coordinates_not_the_drive() -> None:
    rig = powered_rig(start_counts=5000)
    done = rig.axis.set_position(100.0)
    assert done.status is CommandStatus.DONE
    rig.cycle(3)
    assert rig.axis.actual_position == pytest.approx(100.0)
    assert set(rig.setpoints[-3:]) == {5000}
    home = rig.axis.home(-20.0)
    assert rig.axis.state is S.HOMING
    rig.cycle()
    assert home.status is CommandStatus.DONE
    assert rig.axis.state is S.STANDSTILL
    assert rig.axis.actual_position == pytest.approx(-20.0)
    move = rig.axis.move_absolute(-19.0, 10.0)
    rig.until(lambda: not move.busy)
    assert rig.setpoints[-1] == 6000


def test_power_off_during_a_move_aborts_it() -> None:
    rig = powered_rig()
    move = rig.axis.move_absolute(100.0, 50.0)
    rig.cycle(5)
    rig.axis.request_power(False)
    rig.cycle()
    assert rig.axis.state is S.DISABLED
    assert move.status is CommandStatus.ABORTED
    rig.cycle(2)
    assert rig.drive.enabled is False
    assert rig.axis.state is S.DISABLED  # not an error: power went off on request


def test_a_gap_in_the_cycles_starts_again_from_disabled() -> None:
    rig = powered_rig()
    rig.axis.move_velocity(10.0, 1)
    rig.cycles += 5  # the PLC was out of RUN for 5 cycles
    rig.drive.enabled = False
    rig.cycle()
    assert rig.axis.state is S.DISABLED
    assert rig.axis.error_id is McErrorId.NONE


def _in_state(state: AxisState) -> AxisRig:
    if state is S.DISABLED:
        return make_rig()
    rig = powered_rig()
    axis = rig.axis
    if state is S.HOMING:
        axis.home(0.0)
    elif state is S.DISCRETE_MOTION:
        axis.move_absolute(100.0, 50.0)
    elif state is S.CONTINUOUS_MOTION:
        axis.move_velocity(10.0, 1)
    elif state is S.STOPPING:
        axis.stop()
    elif state is S.ERROR_STOP:
        rig.drive.faulted = True
        rig.cycle()
    assert axis.state is state
    return rig


COMMANDS: dict[str, tuple[AxisEvent, Callable[[AxisRig], MotionCommand]]] = {
    "home": (AxisEvent.HOME, lambda r: r.axis.home(0.0)),
    "move_absolute": (AxisEvent.DISCRETE_MOVE, lambda r: r.axis.move_absolute(1.0, 10.0)),
    "move_relative": (AxisEvent.DISCRETE_MOVE, lambda r: r.axis.move_relative(1.0, 10.0)),
    "move_additive": (AxisEvent.DISCRETE_MOVE, lambda r: r.axis.move_additive(1.0, 10.0)),
    "halt": (AxisEvent.DISCRETE_MOVE, lambda r: r.axis.halt()),
    "move_velocity": (AxisEvent.CONTINUOUS_MOVE, lambda r: r.axis.move_velocity(5.0, 1)),
    "stop": (AxisEvent.STOP, lambda r: r.axis.stop()),
    "set_position": (AxisEvent.SET_POSITION, lambda r: r.axis.set_position(3.0)),
    "reset": (AxisEvent.RESET, lambda r: r.axis.reset()),
}
CASES = [(state, name) for state in AxisState for name in COMMANDS]


@pytest.mark.parametrize(("state", "name"), CASES, ids=[f"{s.name}-{n}" for s, n in CASES])
def test_each_command_in_each_state(state: AxisState, name: str) -> None:
    event, give = COMMANDS[name]
    expected = EXPECTED[state][COLUMNS.index(event)]
    rig = _in_state(state)
    command = give(rig)
    if expected is None:
        assert command.status is CommandStatus.ERROR
        assert command.error_id is McErrorId.STATE_REFUSED
        assert rig.axis.state is state  # a refused command changes nothing
    else:
        assert command.status is not CommandStatus.ERROR
        # A reset leaves ErrorStop once the drive's fault is cleared (next cycles).
        assert rig.axis.state is (state if event is AxisEvent.RESET else expected)


def test_cold_start_returns_the_axis_to_its_state_at_start() -> None:
    from function_blocks.motion.axis_cycle import AxisCycle

    rig = powered_rig(start_counts=1000)
    rig.axis.set_position(50.0)
    rig.drive.faulted = True
    rig.cycle()
    assert rig.axis.state is S.ERROR_STOP
    block = AxisCycle("axis.x")
    block.bind_axis(rig.axis)
    block.reset()  # what the PLC's cold reset does to every block
    assert rig.axis.state is S.DISABLED and rig.axis.error_id is McErrorId.NONE
    rig.drive.faulted = False
    rig.cycle()
    assert rig.axis.actual_position == pytest.approx(1.0)  # the offset is gone
