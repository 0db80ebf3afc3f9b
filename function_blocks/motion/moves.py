"""``MC_MoveAbsolute``, ``MC_MoveRelative``, ``MC_MoveAdditive``: discrete moves.

Each plans a jerk-limited move from the axis's present set-point (position, velocity,
acceleration), so a move given while another runs takes over without a step in
velocity (BufferMode mcAborting). ``Acceleration``, ``Deceleration`` and ``Jerk`` of 0
mean the axis's limits; any value is limited to them. ``Done`` comes in the cycle the
set-point reaches the target count.
"""

from __future__ import annotations

from function_blocks.motion.execute_block import MotionBlock
from runtime.function_block import Input
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.command import CommandKind, MotionCommand


class _DiscreteMove(MotionBlock):
    Velocity = Input[float](IecType.LREAL, unit="unit/s", doc="peak velocity (> 0)")
    Acceleration = Input[float](IecType.LREAL, unit="unit/s^2", doc="0: the axis limit")
    Deceleration = Input[float](IecType.LREAL, unit="unit/s^2", doc="0: the axis limit")
    Jerk = Input[float](IecType.LREAL, unit="unit/s^3", doc="0: the axis limit")


class MC_MoveAbsolute(_DiscreteMove):  # noqa: N801 - PLCopen name
    """Move to ``Position`` and stop there."""

    kind = CommandKind.MOVE_ABSOLUTE
    Position = Input[float](IecType.LREAL, unit="unit", doc="target position")

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.move_absolute(float(self.Position), float(self.Velocity),
                                  float(self.Acceleration), float(self.Deceleration),
                                  float(self.Jerk))


class MC_MoveRelative(_DiscreteMove):  # noqa: N801 - PLCopen name
    """Move by ``Distance`` from the set-point position at the rising edge."""

    kind = CommandKind.MOVE_RELATIVE
    Distance = Input[float](IecType.LREAL, unit="unit", doc="signed distance")

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.move_relative(float(self.Distance), float(self.Velocity),
                                  float(self.Acceleration), float(self.Deceleration),
                                  float(self.Jerk))


class MC_MoveAdditive(_DiscreteMove):  # noqa: N801 - PLCopen name
    """Add ``Distance`` to the target of the running discrete move (in other states, to
    the set-point position)."""

    kind = CommandKind.MOVE_ADDITIVE
    Distance = Input[float](IecType.LREAL, unit="unit", doc="signed distance")

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.move_additive(float(self.Distance), float(self.Velocity),
                                  float(self.Acceleration), float(self.Deceleration),
                                  float(self.Jerk))
