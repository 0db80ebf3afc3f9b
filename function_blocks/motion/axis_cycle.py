"""The block that runs one axis's cycle, first in its task (the PLC builder adds it).

Like an NC task's cycle in TwinCAT, it runs before the program's blocks: it reads the
drive's latched variables, supervises, and writes the set-point of this cycle; the
motion blocks after it see the axis as it is now and give commands for the next cycle.
Its name in the task's block statistics is ``axis.<name>``, so its cost per cycle is in
every report; the PLC's cold reset (``reset``) cold-starts the axis. An axis entering
ErrorStop is a WARNING fault naming the ErrorID (the PLC goes on: the axis's blocks
report the error).
"""

from __future__ import annotations

from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock
from runtime.motion.axis import McAxis
from runtime.motion.state_diagram import AxisState


class AxisCycle(FunctionBlock):
    """Calls :meth:`McAxis.cycle` each cycle (no ports)."""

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
        error = axis.state is AxisState.ERROR_STOP
        if error and not self._was_error:
            self.fault(ctx, "axis_error_stop",
                       f"axis {axis.name}: ErrorStop, AxisErrorID 16#{int(axis.error_id):04X} "
                       f"({axis.error_id.name})", Severity.WARNING)
        self._was_error = error
