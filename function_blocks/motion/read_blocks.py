"""``MC_ReadStatus``, ``MC_ReadActualPosition``, ``MC_ReadActualVelocity``,
``MC_ReadAxisError``: ``Enable`` blocks, ``Valid`` while enabled and bound to an axis."""

from __future__ import annotations

from function_blocks.motion.axis_block import AxisBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState


class _ReadBlock(AxisBlock):
    Enable = Input[bool](IecType.BOOL, doc="TRUE: read every cycle")
    Valid = Output[bool](IecType.BOOL, doc="the outputs hold the axis's values")
    Busy = Output[bool](IecType.BOOL)
    Error = Output[bool](IecType.BOOL)
    ErrorID = Output[int](IecType.WORD)

    def call(self, ctx: CycleContext) -> None:
        enabled = bool(self.Enable)
        axis = self.axis_of(ctx)
        self.Busy = enabled
        self.Error = enabled and axis is None
        self.ErrorID = int(McErrorId.NO_AXIS) if self.Error else 0
        self.Valid = enabled and axis is not None
        if self.Valid and axis is not None:
            self.read(axis)
        else:
            self.clear()

    def read(self, axis: McAxis) -> None:
        raise NotImplementedError

    def clear(self) -> None:
        raise NotImplementedError


class MC_ReadStatus(_ReadBlock):  # noqa: N801 - PLCopen name
    """The axis's state in the PLCopen state diagram, one BOOL per state."""

    ErrorStop = Output[bool](IecType.BOOL)
    Disabled = Output[bool](IecType.BOOL)
    Stopping = Output[bool](IecType.BOOL)
    Homing = Output[bool](IecType.BOOL)
    Standstill = Output[bool](IecType.BOOL)
    DiscreteMotion = Output[bool](IecType.BOOL)
    ContinuousMotion = Output[bool](IecType.BOOL)
    SynchronizedMotion = Output[bool](IecType.BOOL, doc="always FALSE (not supported)")
    State = Output[int](IecType.INT, doc="AxisState code (0 Disabled .. 6 ErrorStop)")

    def read(self, axis: McAxis) -> None:
        state = axis.state
        self.ErrorStop = state is AxisState.ERROR_STOP
        self.Disabled = state is AxisState.DISABLED
        self.Stopping = state is AxisState.STOPPING
        self.Homing = state is AxisState.HOMING
        self.Standstill = state is AxisState.STANDSTILL
        self.DiscreteMotion = state is AxisState.DISCRETE_MOTION
        self.ContinuousMotion = state is AxisState.CONTINUOUS_MOTION
        self.SynchronizedMotion = False
        self.State = state.value

    def clear(self) -> None:
        self.ErrorStop = self.Disabled = self.Stopping = self.Homing = False
        self.Standstill = self.DiscreteMotion = self.ContinuousMotion = False
        self.SynchronizedMotion = False
        self.State = 0


class MC_ReadActualPosition(_ReadBlock):  # noqa: N801 - PLCopen name
    """The actual position of the drive, in axis units."""

    Position = Output[float](IecType.LREAL, unit="unit")

    def read(self, axis: McAxis) -> None:
        self.Position = axis.actual_position

    def clear(self) -> None:
        self.Position = 0.0


class MC_ReadActualVelocity(_ReadBlock):  # noqa: N801 - PLCopen name
    """The actual velocity (change of the actual position per cycle), units/s."""

    Velocity = Output[float](IecType.LREAL, unit="unit/s")

    def read(self, axis: McAxis) -> None:
        self.Velocity = axis.actual_velocity

    def clear(self) -> None:
        self.Velocity = 0.0


class MC_ReadAxisError(_ReadBlock):  # noqa: N801 - PLCopen name
    """Why the axis is in ErrorStop (``AxisErrorID``, an McErrorId code; 0: none)."""

    AxisErrorID = Output[int](IecType.DWORD)

    def read(self, axis: McAxis) -> None:
        self.AxisErrorID = int(axis.error_id)

    def clear(self) -> None:
        self.AxisErrorID = 0
