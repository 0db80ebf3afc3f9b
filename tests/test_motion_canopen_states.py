"""Every command in every state of the PLCopen diagram, on the wire: one axis on a
simulated CANopen drive through the master (virtual clock), allowed or refused as the
diagram says (the same expected table as ``test_motion_state_diagram.py``)."""

from __future__ import annotations

from types import SimpleNamespace

from test_motion_axis import COMMANDS
from test_motion_canopen_wire import Line, line
from test_motion_state_diagram import COLUMNS, EXPECTED

from runtime.drivers.cia402.state import Cia402State
from runtime.motion.command import CommandStatus
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisEvent, AxisState

S = AxisState


def _standstill(ln: Line) -> None:
    """Back to Standstill from wherever the last case left the axis."""
    axis = ln.axes[0]
    axis.request_power(True)
    if axis.state is S.ERROR_STOP:
        axis.reset()
    elif axis.state in (S.DISCRETE_MOTION, S.CONTINUOUS_MOTION, S.STOPPING, S.HOMING):
        stop = axis.stop(0.0, 0.0)
        if stop.status is not CommandStatus.ERROR:
            axis.release_stop(stop)
    ln.until(lambda: axis.state is S.STANDSTILL and axis.setpoint.velocity == 0.0,
             limit=200)


def _enter(ln: Line, state: AxisState) -> None:
    axis = ln.axes[0]
    if state is S.DISABLED:
        axis.request_power(False)
        ln.until(lambda: axis.state is S.DISABLED, limit=10)
    elif state is S.HOMING:
        axis.home(axis.actual_position)
    elif state is S.DISCRETE_MOTION:
        axis.move_absolute(axis.setpoint.position + 5.0, 20.0)
    elif state is S.CONTINUOUS_MOTION:
        axis.move_velocity(20.0, 1)
    elif state is S.STOPPING:
        axis.stop()
    elif state is S.ERROR_STOP:
        ln.bus.sim.inject_emcy(1, 0x2310)
        ln.until(lambda: axis.state is S.ERROR_STOP, limit=10)
    assert axis.state is state


def test_each_command_in_each_state_on_the_wire() -> None:
    checked = 0
    with line(n_drives=1) as ln:
        axis = ln.axes[0]
        holder = SimpleNamespace(axis=axis)
        for state in AxisState:
            for name, (event, give) in COMMANDS.items():
                _standstill(ln)
                _enter(ln, state)
                expected = EXPECTED[state][COLUMNS.index(event)]
                command = give(holder)  # type: ignore[arg-type]
                if expected is None:
                    assert command.error_id is McErrorId.STATE_REFUSED, (state, name)
                    assert axis.state is state, (state, name)
                else:
                    assert command.status is not CommandStatus.ERROR, (state, name)
                    assert axis.state is (state if event is AxisEvent.RESET else expected)
                ln.cycle()  # the command reaches the drive (or nothing does)
                checked += 1
        _standstill(ln)
        assert ln.bus.states() == [Cia402State.OPERATION_ENABLED.value]
    assert checked == len(AxisState) * len(COMMANDS)
