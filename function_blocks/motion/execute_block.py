"""The PLCopen rules of a block started by a rising edge of ``Execute``.

- The inputs are read (latched) on the rising edge only; the command is given then.
- ``Busy``, ``Done``, ``CommandAborted`` and ``Error`` are mutually exclusive: ``Busy``
  until the command ends, then exactly one of the other three.
- An ending output is held while ``Execute`` stays TRUE and reset when it falls; when
  ``Execute`` was already FALSE as the command ended, the output is TRUE for one cycle.
- ``ErrorID`` is non-zero only with ``Error``.
"""

from __future__ import annotations

from typing import ClassVar

from function_blocks.motion.axis_block import AxisBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis
from runtime.motion.command import CommandKind, CommandStatus, MotionCommand
from runtime.motion.error_ids import McErrorId

MC_ABORTING = 0
"""``MC_BufferMode`` mcAborting, the only buffer mode supported."""


class ExecuteBlock(AxisBlock):
    """An ``Execute`` block: subclasses give :attr:`kind` and :meth:`issue`."""

    kind: ClassVar[CommandKind]
    """What the block's command asks (named in a refusal)."""

    Execute = Input[bool](IecType.BOOL, doc="rising edge: latch the inputs and start")
    Done = Output[bool](IecType.BOOL, doc="the command completed")
    Busy = Output[bool](IecType.BOOL, doc="the command has not ended")
    Error = Output[bool](IecType.BOOL, doc="the command was refused or failed")
    ErrorID = Output[int](IecType.WORD, doc="McErrorId code while Error (0 otherwise)")

    def setup(self) -> None:
        super().setup()
        self._command: MotionCommand | None = None
        self._previous_execute = False
        self._shown = False

    def issue(self, axis: McAxis) -> MotionCommand:
        """Give the command to ``axis`` with the inputs of this cycle."""
        raise NotImplementedError

    def follow(self, axis: McAxis, command: MotionCommand, execute: bool) -> None:
        """Each cycle after the edge, while the command is kept (a stop's hold)."""

    def call(self, ctx: CycleContext) -> None:
        execute = bool(self.Execute)
        axis = self.axis_of(ctx)
        if execute and not self._previous_execute:
            self._command = (MotionCommand.refused(self.kind, McErrorId.NO_AXIS)
                             if axis is None else self.issue(axis))
            self._shown = False
        self._previous_execute = execute
        command = self._command
        if command is not None and axis is not None:
            self.follow(axis, command, execute)
        self._show(command, execute)

    def _show(self, command: MotionCommand | None, execute: bool) -> None:
        status = None if command is None else command.status
        if status is not None and status is not CommandStatus.BUSY:
            if self._shown and not execute:
                self._command = None
                status = None
            else:
                self._shown = True
        self.Busy = status is CommandStatus.BUSY
        self.Done = status is CommandStatus.DONE
        self.Error = status is CommandStatus.ERROR
        self.ErrorID = int(command.error_id) if self.Error and command is not None else 0
        self.show_more(command if status is not None else None, status)

    def show_more(self, command: MotionCommand | None, status: CommandStatus | None) -> None:
        """Outputs beyond the four common ones (``Active``, ``CommandAborted``...)."""


class MotionBlock(ExecuteBlock):
    """An ``Execute`` block that takes control of the axis: ``Active``, ``CommandAborted``
    and ``BufferMode`` (only mcAborting)."""

    BufferMode = Input[int](IecType.INT, default=MC_ABORTING,
                            doc="MC_BufferMode: 0 = mcAborting (the only one supported)")
    Active = Output[bool](IecType.BOOL, doc="the command has control of the axis")
    CommandAborted = Output[bool](IecType.BOOL, doc="another command took the axis over")

    def issue(self, axis: McAxis) -> MotionCommand:
        if int(self.BufferMode) != MC_ABORTING:
            return MotionCommand.refused(self.kind, McErrorId.BUFFER_MODE_UNSUPPORTED)
        return self.start(axis)

    def start(self, axis: McAxis) -> MotionCommand:
        """Give the command (the buffer mode was checked)."""
        raise NotImplementedError

    def show_more(self, command: MotionCommand | None, status: CommandStatus | None) -> None:
        self.Active = bool(command is not None and status is CommandStatus.BUSY
                           and command.active)
        self.CommandAborted = status is CommandStatus.ABORTED
