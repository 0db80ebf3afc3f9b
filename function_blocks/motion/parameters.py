"""``MC_ReadParameter`` and ``MC_WriteParameter``: the axis's limits and supervision by
PLCopen parameter number (:class:`runtime.motion.axis_parameters.AxisParameter`)."""

from __future__ import annotations

from function_blocks.motion.axis_block import AxisBlock
from function_blocks.motion.execute_block import ExecuteBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.axis_parameters import read_parameter, write_parameter
from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.error_ids import McErrorId


class MC_ReadParameter(AxisBlock):  # noqa: N801 - PLCopen name
    """``Value`` of parameter ``ParameterNumber`` every cycle while ``Enable``."""

    Enable = Input[bool](IecType.BOOL)
    ParameterNumber = Input[int](IecType.INT, doc="MC_AxisParameter number (1..17)")
    Valid = Output[bool](IecType.BOOL)
    Busy = Output[bool](IecType.BOOL)
    Error = Output[bool](IecType.BOOL)
    ErrorID = Output[int](IecType.WORD)
    Value = Output[float](IecType.LREAL, doc="in axis units; BOOL parameters 1.0 / 0.0")

    def call(self, ctx: CycleContext) -> None:
        enabled = bool(self.Enable)
        axis = self.axis_of(ctx)
        value = None if axis is None else read_parameter(axis, int(self.ParameterNumber))
        self.Busy = enabled
        self.Valid = enabled and value is not None
        self.Error = enabled and value is None
        self.ErrorID = 0 if not self.Error else int(
            McErrorId.NO_AXIS if axis is None else McErrorId.INVALID_PARAMETER_NUMBER)
        self.Value = value if self.Valid and value is not None else 0.0


class MC_WriteParameter(ExecuteBlock):  # noqa: N801 - PLCopen name
    """Set parameter ``ParameterNumber`` to ``Value`` on the rising edge of ``Execute``."""

    kind = CommandKind.WRITE_PARAMETER
    ParameterNumber = Input[int](IecType.INT, doc="MC_AxisParameter number (1..17)")
    Value = Input[float](IecType.LREAL, doc="in axis units; BOOL parameters: non-zero TRUE")

    def issue(self, axis: McAxis) -> MotionCommand:
        refused = write_parameter(axis, int(self.ParameterNumber), float(self.Value))
        if refused is not McErrorId.NONE:
            return MotionCommand.refused(self.kind, refused)
        command = MotionCommand(self.kind)
        command.finish()
        return command
