"""One command given to an axis and what became of it, as the block that gave it sees it."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from runtime.motion.error_ids import McErrorId


class CommandKind(Enum):
    """What a command asks of the axis."""

    MOVE_ABSOLUTE = "move_absolute"
    MOVE_RELATIVE = "move_relative"
    MOVE_ADDITIVE = "move_additive"
    MOVE_VELOCITY = "move_velocity"
    HALT = "halt"
    STOP = "stop"
    HOME = "home"
    SET_POSITION = "set_position"
    RESET = "reset"
    WRITE_PARAMETER = "write_parameter"


class CommandStatus(Enum):
    """Where a command is: running, or one of its three ends."""

    BUSY = "busy"
    DONE = "done"
    ABORTED = "aborted"
    """Another command took the axis over (BufferMode Aborting), or power went off."""
    ERROR = "error"
    """Refused when given, or the axis went to ErrorStop while it had control."""


@dataclass
class MotionCommand:
    """A command's state, updated by the axis and read by its block each cycle.

    Attributes
    ----------
    kind
        What was asked.
    status
        Busy, or how it ended.
    error_id
        Why it ended in ERROR.
    active
        The command has control of the axis (a move, a halt, a stop, homing).
    in_velocity
        A velocity move runs at its commanded velocity.
    held
        A stop whose block's ``Execute`` is still TRUE: the axis stays in Stopping.
    """

    kind: CommandKind
    status: CommandStatus = CommandStatus.BUSY
    error_id: McErrorId = McErrorId.NONE
    active: bool = False
    in_velocity: bool = False
    held: bool = False

    @property
    def busy(self) -> bool:
        """Not ended yet."""
        return self.status is CommandStatus.BUSY

    def finish(self) -> None:
        """Ended as asked."""
        self._end(CommandStatus.DONE)

    def abort(self) -> None:
        """Taken over by another command."""
        self._end(CommandStatus.ABORTED)

    def fail(self, error_id: McErrorId) -> None:
        """Ended in error ``error_id``."""
        self.error_id = error_id
        self._end(CommandStatus.ERROR)

    def _end(self, status: CommandStatus) -> None:
        if self.status is CommandStatus.BUSY:
            self.status = status
        self.active = False
        self.in_velocity = False

    @classmethod
    def refused(cls, kind: CommandKind, error_id: McErrorId) -> MotionCommand:
        """A command that ended in error when it was given."""
        command = cls(kind)
        command.fail(error_id)
        return command
