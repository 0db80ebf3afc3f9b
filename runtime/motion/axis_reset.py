"""``MC_Reset`` of an axis: a fault reset pulse to the drive, then out of ErrorStop once
the drive is out of Fault and the axis at rest, or RESET_FAILED after
``reset_timeout_s``."""

from __future__ import annotations

from enum import Enum

from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.error_ids import McErrorId


class ResetOutcome(Enum):
    """What a cycle of the reset found."""

    WAITING = "waiting"
    RESET = "reset"
    """The axis leaves ErrorStop now."""


class AxisReset:
    """The reset command under way of one axis (at most one).

    Parameters
    ----------
    timeout_s
        How long the drive may stay faulted (or the axis moving) after the request.
    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self.pulse = False
        """The drive's ``fault_reset`` this cycle (one cycle per request)."""
        self._command: MotionCommand | None = None
        self._waited_s = 0.0

    @property
    def pending(self) -> bool:
        """A reset is under way."""
        return self._command is not None

    def request(self, refused: bool, in_error_stop: bool) -> MotionCommand:
        """A new ``MC_Reset``: refused (the state diagram has no reset here), done at
        once outside ErrorStop, else under way (an earlier one is aborted)."""
        command = MotionCommand(CommandKind.RESET)
        if refused:
            command.fail(McErrorId.STATE_REFUSED)
            return command
        if not in_error_stop:
            command.finish()
            return command
        if self._command is not None:
            self._command.abort()
        self._command = command
        self._waited_s = 0.0
        self.pulse = True
        return command

    def take_pulse(self) -> bool:
        """The fault reset of this cycle's outputs (then cleared)."""
        pulse, self.pulse = self.pulse, False
        return pulse

    def advance(self, in_error_stop: bool, ready: bool, dt_s: float) -> ResetOutcome:
        """One cycle: ``ready`` (drive out of Fault, axis at rest) resets the axis."""
        command = self._command
        if command is None:
            return ResetOutcome.WAITING
        if not in_error_stop:
            command.finish()
            self._command = None
            return ResetOutcome.WAITING
        self._waited_s += dt_s
        if ready:
            command.finish()
            self._command = None
            return ResetOutcome.RESET
        if self._waited_s > self.timeout_s:
            command.fail(McErrorId.RESET_FAILED)
            self._command = None
        return ResetOutcome.WAITING
