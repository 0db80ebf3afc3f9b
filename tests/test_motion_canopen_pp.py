"""A PLCopen axis in profile position (``mode: pp``) on a simulated CANopen drive,
through the master, on the virtual clock: the profile written by SDO, the set-point
handshake (controlword bits 4/5, statusword bit 12), target reached (bit 10), a newer
move aborting the running one, halt (bit 8) and stop, the refused velocity move."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from contextlib import contextmanager

from canopen_rig import PERIOD_S, rig
from test_motion_canopen_wire import CPU, LIMITS, Line

from function_blocks.motion import (
    MC_Halt,
    MC_MoveAbsolute,
    MC_MoveRelative,
    MC_MoveVelocity,
    MC_Power,
    MC_Stop,
)
from runtime.drivers.cia402.roles import DriveVariables
from runtime.faults import Severity
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig, OperatingMode
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState
from tools.sim.drive_profiles import PP_MODE

S = AxisState
NEW, ACK = 1 << 4, 1 << 12


@contextmanager
def pp_line() -> Iterator[Line]:
    with rig(n_drives=1, positions=[5000.0], drive_extra={"mode": "pp"}) as (bus, _):
        config = AxisConfig(counts_per_unit=CPU, following_error_window=5.0,
                            position_min=-1000.0, position_max=1000.0,
                            mode=OperatingMode.PP, **LIMITS)
        axis = McAxis("winch1", DriveVariables.resolve(bus.image, "drives", "winch1"),
                      config)
        ln = Line(bus, [axis])
        ln.add(MC_Power, 0, Enable=True)
        ln.until(lambda: axis.state is S.STANDSTILL, limit=50)
        assert bus.sim.model(1).mode_display == PP_MODE
        yield ln


def positions(ln: Line, cycles: int) -> list[int]:
    """The drive's position after each of ``cycles`` cycles (counts)."""
    out = []
    for _ in range(cycles):
        ln.cycle()
        out.append(ln.bus.sim.model(1).position_actual_counts)
    return out


def velocities(counts: list[int]) -> list[float]:
    return [(b - a) / CPU / PERIOD_S for a, b in itertools.pairwise(counts)]


def errors(ln: Line) -> list[str]:
    return [f.code for f in ln.bus.faults if f.severity >= Severity.ERROR]


def test_a_move_is_one_set_point_run_by_the_drive_and_lands_on_the_count() -> None:
    with pp_line() as ln:
        axis = ln.axes[0]
        move = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=123.456, Velocity=150.0)
        bits: list[int] = []
        words: list[int] = []
        counts: list[int] = []
        for _ in range(300):
            ln.cycle()
            bits.append(int(axis.drive.control_bits.value))
            words.append(int(axis.drive.statusword.value))
            counts.append(ln.bus.sim.model(1).position_actual_counts)
            if move.Done:  # type: ignore[attr-defined]
                break
        assert move.Done and axis.state is S.STANDSTILL  # type: ignore[attr-defined]
        assert counts[-1] == 123456 and ln.bus.sim.model(1).velocity_counts_s == 0.0
        # The profile reached the drive by SDO before the set-point.
        profile = ln.bus.sim.model(1).profile
        assert profile.profile_velocity_counts_s == 150_000.0
        assert profile.acceleration_counts_s2 == 2_000_000.0
        # The handshake: bit 4 held until bit 12 came back, then cleared.
        first_new = next(k for k, b in enumerate(bits) if b & NEW)
        first_ack = next(k for k, w in enumerate(words) if w & ACK)
        assert first_ack >= first_new and not bits[first_ack] & NEW
        assert sum(1 for b in bits if b & NEW) <= 3
        # The drive's trapezoid: at most 150 mm/s (one count of rounding).
        assert max(velocities(counts)) <= 150.0 + 1.0 / CPU / PERIOD_S
        assert errors(ln) == []


def test_a_newer_move_takes_over_at_once_without_a_velocity_step() -> None:
    with pp_line() as ln:
        axis = ln.axes[0]
        first = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=300.0, Velocity=200.0)
        counts = positions(ln, 40)
        second = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=-20.0, Velocity=100.0)
        for _ in range(400):
            ln.cycle()
            counts.append(ln.bus.sim.model(1).position_actual_counts)
            if second.Done:  # type: ignore[attr-defined]
                break
        assert first.CommandAborted and second.Done  # type: ignore[attr-defined]
        assert counts[-1] == -20000 and axis.state is S.STANDSTILL
        v = velocities(counts)
        steps = [abs(b - a) for a, b in itertools.pairwise(v)]
        assert max(steps) <= 2000.0 * PERIOD_S + 2.0 / CPU / PERIOD_S
        assert errors(ln) == []


def test_halt_stops_and_the_drive_does_not_resume_the_old_target() -> None:
    with pp_line() as ln:
        axis = ln.axes[0]
        ln.add(MC_MoveAbsolute, 0, Execute=True, Position=400.0, Velocity=200.0)
        ln.cycle(40)
        halt = ln.add(MC_Halt, 0, Execute=True, Deceleration=1000.0)
        ln.until(lambda: halt.Done, limit=100)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL
        assert ln.bus.sim.model(1).profile.deceleration_counts_s2 == 1_000_000.0
        stood = ln.bus.sim.model(1).position_actual_counts
        assert 5000 < stood < 400_000
        assert positions(ln, 30)[-1] == stood
        relative = ln.add(MC_MoveRelative, 0, Execute=True, Distance=-10.0, Velocity=50.0)
        ln.until(lambda: relative.Done, limit=200)  # type: ignore[attr-defined]
        ln.cycle(2)
        assert ln.bus.sim.model(1).position_actual_counts == stood - 10_000
        assert errors(ln) == []


def test_stop_holds_stopping_until_released_and_velocity_moves_are_refused() -> None:
    with pp_line() as ln:
        axis = ln.axes[0]
        ln.add(MC_MoveAbsolute, 0, Execute=True, Position=400.0, Velocity=200.0)
        ln.cycle(30)
        stop = ln.add(MC_Stop, 0, Execute=True)
        ln.until(lambda: stop.Done, limit=100)  # type: ignore[attr-defined]
        assert axis.state is S.STOPPING
        refused = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=0.0, Velocity=50.0)
        ln.cycle()
        assert refused.ErrorID == McErrorId.STATE_REFUSED  # type: ignore[attr-defined]
        stop.Execute = False  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=10)
        stood = ln.bus.sim.model(1).position_actual_counts
        assert positions(ln, 20)[-1] == stood
        velocity = ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=10.0)
        ln.cycle()
        assert velocity.Error  # type: ignore[attr-defined]
        assert velocity.ErrorID == McErrorId.MODE_REFUSED  # type: ignore[attr-defined]
        assert errors(ln) == []


def test_power_off_during_a_move_and_on_again_stands_where_the_drive_stopped() -> None:
    with pp_line() as ln:
        axis = ln.axes[0]
        power = ln.blocks[0]
        move = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=400.0, Velocity=200.0)
        ln.cycle(30)
        power.Enable = False  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.DISABLED, limit=5)
        assert move.CommandAborted  # type: ignore[attr-defined]
        ln.cycle(30)
        stood = ln.bus.sim.model(1).position_actual_counts
        power.Enable = True  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=50)
        assert positions(ln, 30)[-1] == stood  # enabled again: the old target is gone
        assert errors(ln) == []
