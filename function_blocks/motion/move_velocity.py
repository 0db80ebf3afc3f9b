"""``MC_MoveVelocity``: run at a velocity until another command takes the axis over.

``InVelocity`` follows the rule of ``Done`` (held while ``Execute`` stays TRUE, one
cycle when it was already FALSE); the block stays ``Busy`` and ``Active`` while the
axis runs at its velocity. A software position limit ahead stops the axis on the limit
(ErrorStop, ``SOFTWARE_LIMIT``).
"""

from __future__ import annotations

from function_blocks.motion.execute_block import MotionBlock
from runtime.function_block import Input, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.command import CommandKind, CommandStatus, MotionCommand
from runtime.motion.direction import Direction


class MC_MoveVelocity(MotionBlock):  # noqa: N801 - PLCopen name
    """Accelerate (jerk-limited) to ``Velocity`` in ``Direction`` and hold it."""

    kind = CommandKind.MOVE_VELOCITY
    Velocity = Input[float](IecType.LREAL, unit="unit/s", doc="speed (>= 0)")
    Acceleration = Input[float](IecType.LREAL, unit="unit/s^2", doc="0: the axis limit")
    Deceleration = Input[float](IecType.LREAL, unit="unit/s^2", doc="0: the axis limit")
    Jerk = Input[float](IecType.LREAL, unit="unit/s^3", doc="0: the axis limit")
    Direction = Input[int](IecType.INT, default=int(Direction.POSITIVE),
                           doc="MC_Direction: 1 positive, 3 negative, 4 current")
    InVelocity = Output[bool](IecType.BOOL, doc="the commanded velocity is reached")

    def setup(self) -> None:
        super().setup()
        self._in_velocity_shown = False

    def start(self, axis: McAxis) -> MotionCommand:
        self._in_velocity_shown = False
        return axis.move_velocity(float(self.Velocity), int(self.Direction),
                                  float(self.Acceleration), float(self.Deceleration),
                                  float(self.Jerk))

    def show_more(self, command: MotionCommand | None, status: CommandStatus | None) -> None:
        super().show_more(command, status)
        reached = bool(command is not None and status is CommandStatus.BUSY
                       and command.in_velocity)
        if reached and (self.Execute or not self._in_velocity_shown):
            self._in_velocity_shown = True
            self.InVelocity = True
        else:
            self.InVelocity = False
