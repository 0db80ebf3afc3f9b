"""A PLCopen axis in profile velocity (``mode: pv``) on a simulated CANopen drive,
through the master, on the virtual clock: the ramps and the target velocity 0x60FF
written by SDO, InVelocity from statusword bit 10, a newer velocity taking over, halt
and stop at rest (bit 12), the software limit ahead, the refused discrete moves."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from canopen_rig import PERIOD_S, rig
from test_motion_canopen_wire import CPU, LIMITS, Line

from function_blocks.motion import (
    MC_Halt,
    MC_MoveAbsolute,
    MC_MoveVelocity,
    MC_Power,
    MC_Stop,
)
from runtime.drivers.cia402.roles import DriveVariables
from runtime.faults import Severity
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig, OperatingMode
from runtime.motion.direction import Direction
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState
from tools.sim.drive_profiles import PV_MODE

S = AxisState


@contextmanager
def pv_line(position_max: float = 1000.0) -> Iterator[Line]:
    with rig(n_drives=1, positions=[5000.0], drive_extra={"mode": "pv"}) as (bus, _):
        config = AxisConfig(counts_per_unit=CPU, following_error_window=5.0,
                            position_min=-1000.0, position_max=position_max,
                            mode=OperatingMode.PV, **LIMITS)
        axis = McAxis("winch1", DriveVariables.resolve(bus.image, "drives", "winch1"),
                      config)
        ln = Line(bus, [axis])
        ln.add(MC_Power, 0, Enable=True)
        ln.until(lambda: axis.state is S.STANDSTILL, limit=50)
        assert bus.sim.model(1).mode_display == PV_MODE
        yield ln


def drive_velocity(ln: Line) -> float:
    """The simulated drive's velocity, mm/s."""
    return ln.bus.sim.model(1).velocity_counts_s / CPU


def errors(ln: Line) -> list[str]:
    return [f.code for f in ln.bus.faults if f.severity >= Severity.ERROR]


def test_a_velocity_move_ramps_to_its_velocity_and_a_newer_one_takes_over() -> None:
    with pv_line() as ln:
        axis = ln.axes[0]
        run = ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=80.0,
                     Acceleration=400.0)
        ln.until(lambda: run.InVelocity, limit=100)  # type: ignore[attr-defined]
        assert axis.state is S.CONTINUOUS_MOTION and drive_velocity(ln) == 80.0
        model = ln.bus.sim.model(1)
        assert model.pv.target_velocity == 80_000.0
        assert model.profile.acceleration_counts_s2 == 400_000.0
        back = ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=50.0,
                      Direction=int(Direction.NEGATIVE))
        ln.until(lambda: back.InVelocity, limit=200)  # type: ignore[attr-defined]
        assert run.CommandAborted and drive_velocity(ln) == -50.0  # type: ignore[attr-defined]
        assert errors(ln) == []


def test_halt_and_stop_end_at_rest() -> None:
    with pv_line() as ln:
        axis = ln.axes[0]
        ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=100.0)
        ln.cycle(30)
        halt = ln.add(MC_Halt, 0, Execute=True, Deceleration=500.0)
        ln.until(lambda: halt.Done, limit=100)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL and drive_velocity(ln) == 0.0
        assert ln.bus.sim.model(1).profile.deceleration_counts_s2 == 500_000.0
        ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=60.0)
        ln.cycle(20)
        stop = ln.add(MC_Stop, 0, Execute=True)
        ln.until(lambda: stop.Done, limit=100)  # type: ignore[attr-defined]
        assert axis.state is S.STOPPING and drive_velocity(ln) == 0.0
        stop.Execute = False  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=10)
        ln.cycle(20)
        assert drive_velocity(ln) == 0.0
        refused = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=10.0, Velocity=10.0)
        ln.cycle()
        assert refused.ErrorID == McErrorId.MODE_REFUSED  # type: ignore[attr-defined]
        assert errors(ln) == []


def test_a_software_limit_ahead_stops_the_axis_before_it() -> None:
    with pv_line(position_max=60.0) as ln:
        axis = ln.axes[0]
        run = ln.add(MC_MoveVelocity, 0, Execute=True, Velocity=100.0)
        ln.until(lambda: axis.state is S.ERROR_STOP, limit=200)
        assert axis.error_id is McErrorId.SOFTWARE_LIMIT
        assert run.ErrorID == McErrorId.SOFTWARE_LIMIT  # type: ignore[attr-defined]
        for _ in range(100):
            ln.cycle()
            if drive_velocity(ln) == 0.0:
                break
        assert drive_velocity(ln) == 0.0
        assert axis.actual_position <= 60.0 + 100.0 * PERIOD_S
        assert errors(ln) == []
