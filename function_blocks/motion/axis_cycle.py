"""The block that runs one axis's cycle, first in its task (the PLC builder adds it).

Like an NC task's cycle in TwinCAT, it runs before the program's blocks: it reads the
drive's latched variables, supervises, and writes the set-point of this cycle; the
motion blocks after it see the axis as it is now and give commands for the next cycle.
Its name in the task's block statistics is ``axis.<name>``, so its cost per cycle is in
every report; the PLC's cold reset (``reset``) cold-starts the axis. An axis entering
ErrorStop is a WARNING fault naming the ErrorID (the PLC goes on: the axis's blocks
report the error). Its outputs are the axis's status, which the builder wires to the
variables ``axes.<name>.state``, ``.position``, ``.velocity`` and ``.error_id``
(declared by ``plc validate`` for every axis), so that the HMI, OPC UA, traces and the
report show each axis as any other variable.
"""

from __future__ import annotations

from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.state_diagram import AxisState

#: PLCopen's names of the states (``MC_ReadStatus``), as the ``state`` output shows them.
STATE_NAMES = {
    AxisState.DISABLED: "Disabled", AxisState.STANDSTILL: "Standstill",
    AxisState.HOMING: "Homing", AxisState.DISCRETE_MOTION: "DiscreteMotion",
    AxisState.CONTINUOUS_MOTION: "ContinuousMotion", AxisState.STOPPING: "Stopping",
    AxisState.ERROR_STOP: "ErrorStop",
}


class AxisCycle(FunctionBlock):
    """Calls :meth:`McAxis.cycle` each cycle; its outputs are the axis's status."""

    state = Output[str](IecType.STRING, doc="PLCopen state: Disabled, Standstill, ...")
    position = Output[float](IecType.LREAL, doc="actual position, axis units")
    velocity = Output[float](IecType.LREAL, doc="actual velocity, axis units/s")
    error_id = Output[int](IecType.UINT, doc="AxisErrorID (0: none)")

    def setup(self) -> None:
        self._axis: McAxis | None = getattr(self, "_axis", None)
        self._was_error = False

    def reset(self) -> None:
        super().reset()
        if self._axis is not None:
            self._axis.cold_start()

    def bind_axis(self, axis: McAxis) -> None:
        """Run ``axis``."""
        self._axis = axis

    def call(self, ctx: CycleContext) -> None:
        axis = self._axis
        if axis is None:
            return
        axis.cycle(ctx.cycle, ctx.dt_s)
        self.state = STATE_NAMES[axis.state]
        self.position = axis.actual_position
        self.velocity = axis.actual_velocity
        self.error_id = int(axis.error_id)
        error = axis.state is AxisState.ERROR_STOP
        if error and not self._was_error:
            self.fault(ctx, "axis_error_stop",
                       f"axis {axis.name}: ErrorStop, AxisErrorID 16#{int(axis.error_id):04X} "
                       f"({axis.error_id.name})", Severity.WARNING)
        self._was_error = error
