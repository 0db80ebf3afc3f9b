"""``MC_Home`` by the drive's own homing (CiA 402 homing mode 6) on a simulated Modbus
drive, on the virtual clock: the mode and the homing objects in every cycle's write,
0x6061 read back, bit 4, statusword bits 10/12/13, back to csp; an error."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from test_modbus_drive_wire import Rig
from test_motion_modbus_profiles import CPU, ModbusLine

from function_blocks.motion import MC_Home, MC_MoveAbsolute, MC_Power
from runtime.drivers.cia402.roles import DriveVariables
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig, DriveHoming, HomingMethod
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState

S = AxisState
EDGE_COUNTS = 20_000.0
CSP = 8


@contextmanager
def homing_line(drive_method: int) -> Iterator[ModbusLine]:
    rig = Rig(sim_options={"home_switches": {"winch2": EDGE_COUNTS}})
    try:
        homing = DriveHoming(drive_method=drive_method, switch_speed=40.0, zero_speed=20.0,
                             acceleration=400.0, offset=1.0)
        rig.driver.configure_drive_homing("winch2", homing.setup(CPU))
        rig.driver.hand_drive_faults_to_axis("winch2", "winch2")
        rig.driver.open()
        axis = McAxis("winch2", DriveVariables.resolve(rig.image, "drives", "winch2"),
                      AxisConfig(counts_per_unit=CPU, velocity=100.0, acceleration=1000.0,
                                 deceleration=1000.0, jerk=20000.0,
                                 following_error_window=5.0, feedback_delay_cycles=2,
                                 homing=HomingMethod.DRIVE, drive_homing=homing))
        ln = ModbusLine(rig, axis)
        ln.add(MC_Power, Enable=True)
        ln.until(lambda: axis.state is S.STANDSTILL, limit=30)
        yield ln
    finally:
        rig.close()


def test_switch_homing_on_a_modbus_drive_then_a_csp_move() -> None:
    with homing_line(drive_method=20) as ln:
        axis = ln.axis
        model = ln.rig.sim.model("winch2")
        home = ln.add(MC_Home, Execute=True, Position=10.0)
        ln.cycle(5)
        assert axis.state is S.HOMING and model.mode_display == 6
        ln.until(lambda: home.Done, limit=300)  # type: ignore[attr-defined]
        assert axis.state is S.STANDSTILL and model.mode_display == CSP
        assert model.homing.switch is not None
        assert model.homing.switch.edge_counts == 1000.0  # the home offset, 1 mm
        counts = model.position_actual_counts
        assert 0 <= counts - 1000 <= 800  # stopped just past the edge, going up
        move = ln.add(MC_MoveAbsolute, Execute=True, Position=30.0, Velocity=50.0)
        ln.until(lambda: move.Done, limit=300)  # type: ignore[attr-defined]
        ln.cycle(3)
        # The home (drive position 1000) reads 10 mm: 30 mm is drive count 21000.
        assert model.position_actual_counts == 21000
        assert ln.errors() == []


def test_a_refused_method_on_a_modbus_drive_is_error_stop() -> None:
    with homing_line(drive_method=1) as ln:
        home = ln.add(MC_Home, Execute=True, Position=0.0)
        ln.until(lambda: home.Error, limit=60)  # type: ignore[attr-defined]
        assert home.ErrorID == McErrorId.HOMING_FAILED  # type: ignore[attr-defined]
        assert ln.axis.state is S.ERROR_STOP
        ln.cycle(5)
        assert ln.rig.sim.model("winch2").mode_display == CSP
        assert "following_error" not in [f.code for f in ln.rig.faults]
        assert ln.errors() == []
