"""``MC_Stop`` and ``MC_Halt``: jerk-limited stops.

``MC_Stop`` puts the axis in Stopping, where every motion command is refused, until
the axis is at rest *and* its ``Execute`` is FALSE (then Standstill). ``MC_Halt`` is a
discrete move to rest (DiscreteMotion, then Standstill) that another move may abort.
"""

from __future__ import annotations

from function_blocks.motion.execute_block import MotionBlock
from runtime.function_block import Input
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.command import CommandKind, MotionCommand


class _StopBlock(MotionBlock):
    Deceleration = Input[float](IecType.LREAL, unit="unit/s^2", doc="0: the axis limit")
    Jerk = Input[float](IecType.LREAL, unit="unit/s^3", doc="0: the axis limit")


class MC_Stop(_StopBlock):  # noqa: N801 - PLCopen name
    """Stop and keep the axis stopped while ``Execute`` is TRUE."""

    kind = CommandKind.STOP

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.stop(float(self.Deceleration), float(self.Jerk))

    def follow(self, axis: McAxis, command: MotionCommand, execute: bool) -> None:
        if not execute:
            axis.release_stop(command)


class MC_Halt(_StopBlock):  # noqa: N801 - PLCopen name
    """Stop; another move may take over at any time."""

    kind = CommandKind.HALT

    def start(self, axis: McAxis) -> MotionCommand:
        return axis.halt(float(self.Deceleration), float(self.Jerk))
