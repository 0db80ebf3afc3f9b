"""PLCopen axes on simulated CANopen CiA 402 drives in CSP, through the master, on the
virtual clock: power, move absolute, abort by a new move, drive fault, reset."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from canopen_rig import AWAIT_S, PERIOD_S, Rig, rig

from function_blocks.motion import MC_MoveAbsolute, MC_Power, MC_ReadStatus, MC_Reset
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State
from runtime.function_block import CycleContext, FunctionBlock
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState

CPU = 1000.0  # counts per mm
LIMITS = {"velocity": 200.0, "acceleration": 2000.0, "deceleration": 2000.0, "jerk": 40000.0}


@dataclass
class Line:
    """Master, simulated drives and one axis per drive, cycled as a PLC task would."""

    bus: Rig
    axes: list[McAxis]
    blocks: list[FunctionBlock] = field(default_factory=list)
    cycles: int = 0
    log: list[list[int]] = field(default_factory=list)
    """Target counts sent per cycle, per axis."""

    def cycle(self, n: int = 1) -> None:
        master = self.bus.master
        for _ in range(n):
            now = self.cycles * PERIOD_S
            master.await_inputs(AWAIT_S)
            master.read_inputs(now)
            for axis in self.axes:
                axis.cycle(self.cycles, PERIOD_S)
            ctx = CycleContext(now, PERIOD_S, self.cycles)
            for block in self.blocks:
                block.call(ctx)
            master.write_outputs(now)
            self.log.append([int(a.drive.target_position.value) for a in self.axes])
            self.cycles += 1

    def add(self, cls: type[FunctionBlock], axis: int, **inputs: object) -> FunctionBlock:
        block = cls(f"{cls.__name__}{axis}", {"Axis": self.axes[axis].name})
        block.bind_axis(self.axes[axis])  # type: ignore[attr-defined]
        for key, value in inputs.items():
            setattr(block, key, value)
        self.blocks.append(block)
        return block

    def until(self, condition: object, limit: int = 600) -> int:
        for k in range(limit):
            if condition():  # type: ignore[operator]
                return k
            self.cycle()
        raise AssertionError(f"not reached in {limit} cycles")


@contextmanager
def line(n_drives: int = 2) -> Iterator[Line]:
    with rig(n_drives=n_drives, positions=[5000.0 * n for n in range(1, n_drives + 1)]) \
            as (bus, _):
        axes = [McAxis(f"winch{n}", DriveVariables.resolve(bus.image, "drives", f"winch{n}"),
                       AxisConfig(counts_per_unit=CPU, following_error_window=5.0,
                                  position_min=-1000.0, position_max=1000.0, **LIMITS))
                for n in bus.sim.node_ids]
        yield Line(bus, axes)


def powered(ln: Line) -> list[FunctionBlock]:
    powers = [ln.add(MC_Power, k, Enable=True) for k in range(len(ln.axes))]
    ln.until(lambda: all(a.state is AxisState.STANDSTILL for a in ln.axes), limit=50)
    return powers


def test_power_then_move_absolute_lands_on_the_count() -> None:
    with line() as ln:
        powers = powered(ln)
        assert all(p.Status for p in powers)  # type: ignore[attr-defined]
        assert ln.bus.states() == [Cia402State.OPERATION_ENABLED.value] * 2
        # Powering on moved nothing: the drives stand where they were.
        assert list(ln.bus.sim.positions_counts()) == [5000, 10000]
        move = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=123.456, Velocity=150.0)
        ln.until(lambda: move.Done, limit=300)  # type: ignore[attr-defined]
        assert ln.log[-1][0] == 123456
        ln.cycle(2)
        assert ln.bus.sim.positions_counts()[0] == 123456
        assert ln.axes[0].actual_position == 123.456
        velocities = [(b[0] - a[0]) / CPU / PERIOD_S for a, b in zip(ln.log, ln.log[1:],
                                                                     strict=False)]
        assert max(velocities) <= 150.0 * 1.01 + 2.0 / CPU / PERIOD_S
        assert ln.axes[1].state is AxisState.STANDSTILL
        assert ln.bus.fault_codes() == []


def test_a_new_move_takes_over_without_a_velocity_step() -> None:
    with line(n_drives=1) as ln:
        powered(ln)
        first = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=300.0, Velocity=200.0)
        second = ln.add(MC_MoveAbsolute, 0, Position=-20.0, Velocity=100.0)
        ln.cycle(40)
        second.Execute = True  # type: ignore[attr-defined]
        start = len(ln.log) - 3
        ln.until(lambda: second.Done, limit=400)  # type: ignore[attr-defined]
        assert first.CommandAborted  # type: ignore[attr-defined]
        counts = [row[0] for row in ln.log[start:]]
        v = [(b - a) / CPU / PERIOD_S for a, b in itertools.pairwise(counts)]
        steps = [abs(y - x) for x, y in itertools.pairwise(v)]
        assert max(steps) <= 2000.0 * PERIOD_S * 1.02 + 2.0 / CPU / PERIOD_S
        ln.cycle(2)
        assert ln.bus.sim.positions_counts()[0] == -20000
        assert ln.bus.fault_codes() == []  # the drive followed: no following error


def test_drive_fault_is_error_stop_in_the_cycle_it_is_latched_then_reset() -> None:
    with line() as ln:
        powered(ln)
        move = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=200.0, Velocity=200.0)
        status = [ln.add(MC_ReadStatus, k, Enable=True) for k in range(2)]
        reset = ln.add(MC_Reset, 0)
        ln.cycle(30)
        ln.bus.sim.inject_emcy(1, 0x2310)  # over-current: fault reaction at the next SYNC
        latched = ln.until(
            lambda: ln.axes[0].drive.state.value in (Cia402State.FAULT.value,
                                                     Cia402State.FAULT_REACTION_ACTIVE.value),
            limit=5)
        assert latched <= 2
        # The axis went to ErrorStop in that very cycle, before any block ran.
        assert ln.axes[0].state is AxisState.ERROR_STOP
        assert ln.axes[0].error_id is McErrorId.DRIVE_FAULT
        assert move.Error and move.ErrorID == McErrorId.DRIVE_FAULT  # type: ignore[attr-defined]
        assert status[0].ErrorStop and status[1].Standstill  # type: ignore[attr-defined]
        assert "EMCY 0x2310" in ln.bus.fault_codes()
        ln.cycle(20)  # the drive's fault reaction ends in FAULT
        assert ln.bus.states()[0] == Cia402State.FAULT.value
        reset.Execute = True  # type: ignore[attr-defined]
        ln.until(lambda: reset.Done, limit=30)  # type: ignore[attr-defined]
        ln.until(lambda: ln.axes[0].state is AxisState.STANDSTILL, limit=30)
        assert ln.bus.states()[0] == Cia402State.OPERATION_ENABLED.value
        # Standstill where the fault reaction left it: no jump on power-on.
        ln.cycle(3)
        stood = ln.bus.sim.positions_counts()[0]
        assert ln.log[-1][0] == stood
