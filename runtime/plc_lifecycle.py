"""The PLC's lifecycle: its state, the faults that move it, the operator commands.

STOP, RUN and ERROR (:class:`runtime.plc_state.PlcState`). Every fault goes through
one :class:`runtime.fault_sink.FaultSink`; the cycle thread drains it at each cycle
boundary (:meth:`PlcLifecycle.handle_faults`), and an ERROR fault takes the safe state.
Operator commands from other threads are queued (:meth:`PlcLifecycle.queue`) and applied
by the cycle thread between cycles (:meth:`PlcLifecycle.apply_commands`).
"""

from __future__ import annotations

import collections

from runtime.drivers.base import Driver
from runtime.errors import PlcError, StateError
from runtime.fault_sink import FaultSink
from runtime.faults import Fault, Severity
from runtime.plc_state import PlcCommand, PlcState
from runtime.process_image import ProcessImage
from runtime.task import Task, WatchdogReaction

FAULTS_KEPT = 1000
"""Faults kept in :attr:`PlcLifecycle.faults`; beyond it the oldest 100 go."""


class PlcLifecycle:
    """The state machine of one PLC and its fault reaction.

    Parameters
    ----------
    image
        The process image (reset by the cold reset).
    tasks
        The tasks, whose blocks the cold reset resets.
    drivers
        The devices that take their safe state outside RUN and get the acknowledge.
    sink
        The fault sink the tasks, blocks and drivers report into.
    """

    def __init__(self, image: ProcessImage, tasks: list[Task], drivers: list[Driver],
                 sink: FaultSink) -> None:
        self.image = image
        self.tasks = tasks
        self.drivers = drivers
        self.sink = sink
        self.state = PlcState.STOP
        self.faults: list[Fault] = []
        """Faults handled so far, oldest first (the list object is never replaced)."""
        self._commands: collections.deque[PlcCommand] = collections.deque()

    def handle_faults(self, time_s: float) -> None:
        """Drain the sink (cycle thread): keep the faults, stamp them with ``time_s``
        (s) when they came without a time, and go to ERROR on an ERROR fault."""
        if not self.sink:
            return  # the common case, several times a tick: nothing to drain
        worst: Severity | None = None
        faults = self.faults
        for fault in self.sink.drain():
            if not fault.time_s:
                fault.time_s = time_s
            faults.append(fault)
            if len(faults) > FAULTS_KEPT:
                del faults[:100]
            if worst is None or fault.severity > worst:
                worst = fault.severity
        if worst is Severity.ERROR and self.state is not PlcState.ERROR:
            self.enter(PlcState.ERROR, time_s)

    def active_faults(self) -> list[Fault]:
        """Faults of ERROR severity not yet acknowledged."""
        return [f for f in self.faults if f.severity is Severity.ERROR and not f.acknowledged]

    def queue(self, name: str) -> None:
        """Queue an operator command by name (thread-safe).

        Raises
        ------
        ValueError
            For an unknown command.
        StateError
            When the command is not accepted in the present state.
        """
        try:
            cmd = PlcCommand(name)
        except ValueError:
            names = ", ".join(c.value for c in PlcCommand)
            raise ValueError(f"unknown command {name!r}; expected one of {names}") from None
        if cmd is PlcCommand.START and self.state is PlcState.ERROR and self.active_faults():
            raise StateError("acknowledge the faults before start")
        self._commands.append(cmd)

    def apply_commands(self, time_s: float) -> None:
        """Apply the queued commands (cycle thread, at a boundary); a command that
        raises is an ERROR fault, reported into the sink."""
        commands = self._commands
        while commands:
            cmd = commands.popleft()
            try:
                self._apply(cmd, time_s)
            except Exception as err:
                self.sink.report(Fault("plc", "command_exception", f"command {cmd.value} "
                                       f"raised {type(err).__name__}: {err}", Severity.ERROR,
                                       time_s))

    def _apply(self, cmd: PlcCommand, time_s: float) -> None:
        if cmd is PlcCommand.START:
            if self.state is PlcState.STOP or (
                self.state is PlcState.ERROR and not self.active_faults()
            ):
                self.enter(PlcState.RUN, time_s)
        elif cmd is PlcCommand.STOP:
            if self.state is PlcState.RUN:
                self.enter(PlcState.STOP, time_s)
        elif cmd is PlcCommand.QUICK_STOP:
            self.sink.report(Fault("operator", "quick_stop", "quick stop by the operator",
                                   Severity.ERROR, time_s))
            self.handle_faults(time_s)
        elif cmd is PlcCommand.ACK:
            for f in self.faults:
                f.acknowledged = True
            if self.state is PlcState.ERROR:
                self.enter(PlcState.STOP, time_s)
            # After the STOP transition: its enter_safe_state must not latch the
            # drivers' safe state again right after the acknowledge released it.
            for d in self.drivers:
                d.acknowledge()
        elif cmd is PlcCommand.RESET:
            self._cold_reset()

    def enter(self, state: PlcState, time_s: float) -> None:
        """Go to ``state``; outside RUN every driver takes its safe state (again)."""
        if state is not PlcState.RUN:
            for d in self.drivers:
                try:
                    d.enter_safe_state()
                except PlcError as err:
                    self.faults.append(Fault(d.name, "safe_state_failed", str(err),
                                             Severity.WARNING, time_s))
        self.state = state

    def _cold_reset(self) -> None:
        for task in self.tasks:
            for call in task.calls:
                call.block.reset()
        for v in self.image:
            v.reset()
        self.state = PlcState.STOP

    def watchdog_tripped(self, task: Task, reaction: WatchdogReaction, virtual: bool,
                         time_s: float) -> None:
        """Report ``task``'s tripped watchdog and take the configured ``reaction``
        (on the ``virtual`` clock only the report)."""
        if virtual:
            # On the virtual clock execution is still timed on the host, whose load is
            # not the PLC's: the trip is reported, but the reaction would make the run
            # depend on the host and so not reproducible. check-cycle runs in real time.
            reaction = WatchdogReaction.WARN
        severity = Severity.ERROR if reaction is WatchdogReaction.SAFE_STATE else Severity.WARNING
        self.sink.report(Fault(task.name, "watchdog",
                               f"cycle {task.last_exec_ms:.2f} ms exceeded the watchdog "
                               f"{task.config.watchdog_s * 1e3:g} ms", severity, time_s,
                               task.cycles))
        if reaction is WatchdogReaction.STOP and self.state is PlcState.RUN:
            self.enter(PlcState.STOP, time_s)
