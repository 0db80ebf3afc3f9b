"""``MC_Power``, ``MC_Reset``, ``MC_SetPosition`` and ``MC_Home``."""

from __future__ import annotations

from function_blocks.motion.axis_block import AxisBlock
from function_blocks.motion.execute_block import ExecuteBlock, MotionBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.error_ids import McErrorId


class MC_Power(AxisBlock):  # noqa: N801 - PLCopen name
    """Switch the drive's power stage on (``Enable``) or off.

    ``Status`` is TRUE while the drive is in Operation enabled; the axis goes from
    Disabled to Standstill then. ``Error`` (``POWER_TIMEOUT``) when the drive does not
    enable within the axis's ``power_timeout_ms``. Enable FALSE takes the axis to
    Disabled from every state but ErrorStop.
    """

    Enable = Input[bool](IecType.BOOL, doc="TRUE: power on")
    Status = Output[bool](IecType.BOOL, doc="the drive's power stage is on")
    Valid = Output[bool](IecType.BOOL, doc="the outputs are valid (the block has an axis)")
    Error = Output[bool](IecType.BOOL)
    ErrorID = Output[int](IecType.WORD)

    def call(self, ctx: CycleContext) -> None:
        axis = self.axis_of(ctx)
        if axis is None:
            self.Status, self.Valid, self.Error = False, False, True
            self.ErrorID = int(McErrorId.NO_AXIS)
            return
        axis.request_power(bool(self.Enable))
        self.Status = axis.powered and bool(self.Enable)
        self.Valid = True
        self.Error = bool(self.Enable) and axis.power_timed_out
        self.ErrorID = int(McErrorId.POWER_TIMEOUT) if self.Error else 0


class MC_Reset(ExecuteBlock):  # noqa: N801 - PLCopen name
    """Leave ErrorStop: fault reset of the drive, then Disabled (Standstill when
    ``MC_Power`` is enabled). Outside ErrorStop it is Done at once."""

    kind = CommandKind.RESET

    def issue(self, axis: McAxis) -> MotionCommand:
        return axis.reset()


class MC_SetPosition(ExecuteBlock):  # noqa: N801 - PLCopen name
    """Shift the axis's coordinates: the present position reads ``Position`` (or
    moves by it when ``Relative``). Allowed in Disabled and Standstill."""

    kind = CommandKind.SET_POSITION
    Position = Input[float](IecType.LREAL, unit="unit")
    Relative = Input[bool](IecType.BOOL, doc="TRUE: add Position to the present one")

    def issue(self, axis: McAxis) -> MotionCommand:
        return axis.set_position(float(self.Position), bool(self.Relative))


class MC_Home(MotionBlock):  # noqa: N801 - PLCopen name
    """Homing by set position (``homing: {method: set_position}``): the axis, at rest,
    takes ``Position`` as its present position (Standstill -> Homing -> Standstill)."""

    kind = CommandKind.HOME
    Position = Input[float](IecType.LREAL, unit="unit", doc="position of the home")

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.home(float(self.Position))
