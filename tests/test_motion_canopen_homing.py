"""``MC_Home`` by the drive's own homing (CiA 402 homing mode 6) on simulated CANopen
drives through the master, on the virtual clock: the mode change and the homing
parameters by SDO, controlword bit 4, statusword bits 10/12/13, the home switch of the
simulated winch, the return to cyclic synchronous position; errors and an interrupt."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import pytest
from canopen_rig import rig
from test_motion_canopen_wire import CPU, LIMITS, Line

from function_blocks.motion import MC_Home, MC_MoveAbsolute, MC_Power, MC_Reset, MC_Stop
from runtime.drivers.cia402.homing import HOMING_MODE, HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State
from runtime.faults import Severity
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig, DriveHoming, HomingMethod
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState

S = AxisState
EDGE_COUNTS = 30_000.0
"""The home switch's edge on the simulated winch (active above), drive counts."""
START_COUNTS = 5_000.0
OFFSET_MM = 2.0
"""0x607C: the drive reads 2000 counts at the home."""
CSP = 8


@contextmanager
def homing_line(drive_method: int) -> Iterator[Line]:
    homing = DriveHoming(drive_method=drive_method, switch_speed=50.0, zero_speed=20.0,
                         acceleration=500.0, offset=OFFSET_MM)
    with rig(n_drives=1, positions=[START_COUNTS],
             sim_options={"home_switches": {"winch1": EDGE_COUNTS}}) as (bus, _):
        config = AxisConfig(counts_per_unit=CPU, following_error_window=5.0,
                            position_min=-1000.0, position_max=1000.0,
                            homing=HomingMethod.DRIVE, drive_homing=homing, **LIMITS)
        bus.master.configure_drive_homing("winch1", homing.setup(CPU))
        bus.master.hand_drive_faults_to_axis("winch1", "winch1")
        axis = McAxis("winch1", DriveVariables.resolve(bus.image, "drives", "winch1"),
                      config)
        ln = Line(bus, [axis])
        ln.add(MC_Power, 0, Enable=True)
        ln.until(lambda: axis.state is S.STANDSTILL, limit=50)
        yield ln


def mode_display(ln: Line) -> int:
    return ln.bus.sim.model(1).mode_display


def errors(ln: Line) -> list[str]:
    return [f.code for f in ln.bus.faults if f.severity >= Severity.ERROR]


def test_home_switch_method_homes_on_the_edge_then_csp_moves_from_there() -> None:
    with homing_line(drive_method=19) as ln:
        axis = ln.axes[0]
        home = ln.add(MC_Home, 0, Execute=True, Position=100.0)
        ln.cycle()
        assert axis.state is S.HOMING and home.Busy  # type: ignore[attr-defined]
        ln.until(lambda: mode_display(ln) == HOMING_MODE, limit=5)
        # Method 19 from below the switch: first away, positive, at the switch speed.
        ln.until(lambda: axis.drive_homing_status is HomingStatus.IN_PROGRESS, limit=5)
        ln.cycle(20)
        assert axis.state is S.HOMING and axis.actual_velocity > 40.0
        ln.until(lambda: home.Done, limit=600)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL
        assert mode_display(ln) == CSP
        model = ln.bus.sim.model(1)
        # The edge reads the home offset in the drive, MC_Home.Position in the axis.
        assert model.homing.switch is not None
        assert model.homing.switch.edge_counts == OFFSET_MM * CPU
        counts = model.position_actual_counts
        assert axis.actual_position == (counts - OFFSET_MM * CPU) / CPU + 100.0
        # The drive stopped just below the edge (method 19 comes down onto it).
        assert 0 < OFFSET_MM * CPU - counts <= 20.0 ** 2 / (2 * 500.0) * CPU + 20.0 * 10
        move = ln.add(MC_MoveAbsolute, 0, Execute=True, Position=150.0, Velocity=100.0)
        ln.until(lambda: move.Done, limit=300)  # type: ignore[attr-defined]
        ln.cycle(2)
        assert model.position_actual_counts == round((150.0 - 100.0 + OFFSET_MM) * CPU)
        assert errors(ln) == []
        assert "following_error" not in ln.bus.fault_codes()


@pytest.mark.parametrize("method", [20, 37])
def test_the_other_switch_method_and_the_present_position_method(method: int) -> None:
    with homing_line(drive_method=method) as ln:
        axis = ln.axes[0]
        home = ln.add(MC_Home, 0, Execute=True, Position=-5.0)
        ln.until(lambda: home.Done, limit=600)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL and mode_display(ln) == CSP
        counts = ln.bus.sim.model(1).position_actual_counts
        if method == 37:
            assert counts == OFFSET_MM * CPU and axis.actual_position == -5.0
        else:
            # Method 20 from below the switch: up onto the edge at the zero speed, and
            # stopped just above it.
            assert 0 <= counts - OFFSET_MM * CPU <= 800
        assert errors(ln) == []


def test_a_homing_error_of_the_drive_is_error_stop_and_reset() -> None:
    with homing_line(drive_method=1) as ln:  # method 1 needs an index pulse: refused
        axis = ln.axes[0]
        home = ln.add(MC_Home, 0, Execute=True, Position=0.0)
        ln.until(lambda: home.Error, limit=30)  # type: ignore[attr-defined]
        assert home.ErrorID == McErrorId.HOMING_FAILED  # type: ignore[attr-defined]
        assert axis.state is S.ERROR_STOP and axis.error_id is McErrorId.HOMING_FAILED
        assert "drive_homing_error" in ln.bus.fault_codes()
        # Bit 13 in homing mode is the homing error, not a following error.
        assert "following_error" not in ln.bus.fault_codes()
        assert errors(ln) == []
        ln.cycle(3)
        assert mode_display(ln) == CSP
        reset = ln.add(MC_Reset, 0, Execute=True)
        ln.until(lambda: reset.Done, limit=30)  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=30)
        assert ln.bus.states()[0] == Cia402State.OPERATION_ENABLED.value


def test_mc_stop_interrupts_the_drives_homing_without_a_jump() -> None:
    with homing_line(drive_method=19) as ln:
        axis = ln.axes[0]
        home = ln.add(MC_Home, 0, Execute=True, Position=0.0)
        ln.cycle(25)
        assert axis.state is S.HOMING and axis.actual_velocity > 40.0
        stop = ln.add(MC_Stop, 0, Execute=True)
        ln.until(lambda: stop.Done, limit=100)  # type: ignore[attr-defined]
        assert home.CommandAborted  # type: ignore[attr-defined]
        assert axis.state is S.STOPPING and mode_display(ln) == CSP
        stop.Execute = False  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=10)
        ln.cycle(5)
        model = ln.bus.sim.model(1)
        assert model.velocity_counts_s == 0.0
        assert int(axis.drive.target_position.value) == model.position_actual_counts
        assert errors(ln) == []




def test_a_drive_fault_during_the_homing_is_error_stop_and_the_drive_back_in_csp() -> None:
    with homing_line(drive_method=19) as ln:
        axis = ln.axes[0]
        home = ln.add(MC_Home, 0, Execute=True, Position=0.0)
        ln.cycle(20)
        assert axis.state is S.HOMING
        ln.bus.sim.inject_emcy(1, 0x2310)
        ln.until(lambda: axis.state is S.ERROR_STOP, limit=5)
        assert axis.error_id is McErrorId.DRIVE_FAULT
        assert home.Error and home.ErrorID == McErrorId.DRIVE_FAULT  # type: ignore[attr-defined]
        ln.until(lambda: axis.drive_homing_status is HomingStatus.IDLE, limit=20)
        assert mode_display(ln) == CSP
        assert errors(ln) == []  # the drive's fault is its axis's: WARNINGs only
        reset = ln.add(MC_Reset, 0, Execute=True)
        ln.until(lambda: reset.Done, limit=50)  # type: ignore[attr-defined]
        ln.until(lambda: axis.state is S.STANDSTILL, limit=30)
        again = ln.add(MC_Home, 0, Execute=True, Position=0.0)
        ln.until(lambda: again.Done, limit=600)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL and mode_display(ln) == CSP
