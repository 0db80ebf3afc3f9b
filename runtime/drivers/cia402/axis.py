"""Master-side CiA 402 axis: from a latched statusword and requests to one controlword.

The axis never blocks and never talks to a bus: each cycle the driver gives it the
statusword latched from the drive and the requests of the program (enable, quick
stop, acknowledge), and sends the one controlword it returns. Faults it detects are
queued as :class:`AxisEvent` and taken by the driver, which reports them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from runtime.drivers.cia402.controlword import Command, ControlBit, controlword
from runtime.drivers.cia402.state import (
    FOLLOWING_ERROR_BIT,
    Cia402State,
    StatusBit,
    decode_state,
)
from runtime.faults import Severity

S = Cia402State


class AxisEventKind(Enum):
    """What an axis detected."""

    DRIVE_FAULT = "drive_fault"
    FOLLOWING_ERROR = "following_error"
    TARGET_UNREACHABLE = "target_unreachable"
    ENABLE_REFUSED = "enable_refused"
    INVALID_STATUSWORD = "invalid_statusword"
    FAULT_RESET_FAILED = "fault_reset_failed"


_SEVERITY: dict[AxisEventKind, Severity] = {
    AxisEventKind.DRIVE_FAULT: Severity.ERROR,
    AxisEventKind.FOLLOWING_ERROR: Severity.ERROR,
    AxisEventKind.TARGET_UNREACHABLE: Severity.WARNING,
    AxisEventKind.ENABLE_REFUSED: Severity.ERROR,
    AxisEventKind.INVALID_STATUSWORD: Severity.WARNING,
    AxisEventKind.FAULT_RESET_FAILED: Severity.ERROR,
}


@dataclass(frozen=True)
class AxisEvent:
    """One fault or warning detected by an axis.

    Attributes
    ----------
    kind
        What was detected; ``kind.value`` is the fault code.
    message
        Human-readable text naming the axis.
    severity
        Reaction class.
    """

    kind: AxisEventKind
    message: str
    severity: Severity


class Cia402Axis:
    """Drives one CiA 402 drive to OPERATION_ENABLED and back, one controlword per cycle.

    Parameters
    ----------
    name
        Axis name used in event messages.
    enable_timeout_cycles
        Cycles the drive may stay in one state while the axis commands it onward
        before ``enable_refused`` is raised.
    quick_stop_hold_cycles
        Cycles the axis holds the quick-stop command in QUICK_STOP_ACTIVE before it
        sends disable voltage itself (when the drive does not report target reached
        and does not leave the state on its own).
    csp
        True in cyclic synchronous position mode, where statusword bit 13 means
        following error.
    fault_reset_attempts
        Rising edges of bit 7 sent for one acknowledge before giving up.
    """

    def __init__(
        self,
        name: str,
        enable_timeout_cycles: int = 50,
        quick_stop_hold_cycles: int = 100,
        csp: bool = True,
        fault_reset_attempts: int = 3,
    ) -> None:
        if enable_timeout_cycles < 1:
            raise ValueError(f"enable_timeout_cycles must be >= 1, found {enable_timeout_cycles}")
        self.name = name
        self.enable_timeout_cycles = enable_timeout_cycles
        self.quick_stop_hold_cycles = quick_stop_hold_cycles
        self.csp = csp
        self.fault_reset_attempts = fault_reset_attempts
        self.state: Cia402State | None = None
        self.statusword = 0
        self.last_controlword = 0
        self._events: list[AxisEvent] = []
        self._prev_statusword = 0
        self._stuck_cycles = 0
        self._stuck_reported = False
        self._qs_cycles = 0
        self._ack_pending = False
        self._reset_edges = 0
        self._invalid_reported = False

    @property
    def operation_enabled(self) -> bool:
        """True when the last statusword reported OPERATION_ENABLED."""
        return self.state is S.OPERATION_ENABLED

    @property
    def de_energized(self) -> bool:
        """True when the drive's last statusword says it applies no torque.

        SWITCH_ON_DISABLED, READY_TO_SWITCH_ON, NOT_READY_TO_SWITCH_ON and FAULT; not
        SWITCHED_ON (power stage on), QUICK_STOP_ACTIVE or an unknown state.
        """
        return self.state in (S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON,
                              S.NOT_READY_TO_SWITCH_ON, S.FAULT)

    @property
    def faulted(self) -> bool:
        """True when the last statusword reported FAULT or FAULT_REACTION_ACTIVE."""
        return self.state in (S.FAULT, S.FAULT_REACTION_ACTIVE)

    def take_events(self) -> list[AxisEvent]:
        """Events detected since the last call (the queue is emptied)."""
        events, self._events = self._events, []
        return events

    def step(
        self,
        statusword: int | None,
        enable: bool,
        quick_stop: bool = False,
        acknowledge: bool = False,
    ) -> int:
        """Next controlword for the drive.

        Parameters
        ----------
        statusword
            Statusword latched this cycle, or None when none arrived (the axis then
            repeats its last controlword, or sends a quick stop when ``quick_stop``).
        enable
            The program wants the drive in OPERATION_ENABLED.
        quick_stop
            Quick stop, then disable voltage; overrides ``enable``.
        acknowledge
            Operator acknowledge: fault reset (a rising edge of bit 7) when faulted.

        Returns
        -------
        int
            Controlword (UINT16) to send this cycle.
        """
        if acknowledge:
            self._ack_pending = True
            self._reset_edges = 0
            self._stuck_reported = False
        if statusword is None:
            if quick_stop:
                # No news of the drive (stale PDO, lost heartbeat): repeating the last
                # word could keep it enabled; a quick stop is safe from every state.
                self.last_controlword = controlword(Command.QUICK_STOP)
            return self.last_controlword
        self._observe(statusword)
        word = self._choose(enable, quick_stop)
        self.last_controlword = word
        return word

    def _observe(self, statusword: int) -> None:
        previous_state = self.state
        self.statusword = statusword
        self.state = decode_state(statusword)
        rising = statusword & ~self._prev_statusword
        self._prev_statusword = statusword
        if self.state is None:
            if not self._invalid_reported:
                self._invalid_reported = True
                self._emit(AxisEventKind.INVALID_STATUSWORD,
                           f"statusword 0x{statusword:04X} matches no CiA 402 state")
            return
        self._invalid_reported = False
        if rising & StatusBit.FAULT:
            self._emit(AxisEventKind.DRIVE_FAULT,
                       f"drive reports FAULT (statusword 0x{statusword:04X})")
        if self.csp and rising & FOLLOWING_ERROR_BIT:
            self._emit(AxisEventKind.FOLLOWING_ERROR,
                       f"following error (statusword bit 13, 0x{statusword:04X})")
        if rising & StatusBit.INTERNAL_LIMIT_ACTIVE and self.state is S.OPERATION_ENABLED:
            self._emit(AxisEventKind.TARGET_UNREACHABLE,
                       "internal limit active: target position outside the drive's limits")
        if self.state is not previous_state:
            self._stuck_cycles = 0
            self._qs_cycles = 0

    def _choose(self, enable: bool, quick_stop: bool) -> int:
        state = self.state
        if state is None:
            return controlword(Command.DISABLE_VOLTAGE)
        if state is S.FAULT:
            return self._fault_word()
        self._ack_pending = False
        if state in (S.FAULT_REACTION_ACTIVE, S.NOT_READY_TO_SWITCH_ON):
            # The drive leaves these states on its own; nothing we send is obeyed.
            return controlword(Command.DISABLE_VOLTAGE)
        if quick_stop:
            return self._quick_stop_word(state)
        if state is S.QUICK_STOP_ACTIVE:
            # Leave quick stop through SWITCH_ON_DISABLED (transition 12); 16 is optional.
            return controlword(Command.DISABLE_VOLTAGE)
        if not enable:
            self._stuck_cycles = 0
            self._stuck_reported = False
            return controlword(Command.SHUTDOWN)
        command = {
            S.SWITCH_ON_DISABLED: Command.SHUTDOWN,
            S.READY_TO_SWITCH_ON: Command.SWITCH_ON,
            S.SWITCHED_ON: Command.ENABLE_OPERATION,
            S.OPERATION_ENABLED: Command.ENABLE_OPERATION,
        }[state]
        if state is S.OPERATION_ENABLED:
            self._stuck_cycles = 0
            self._stuck_reported = False
        else:
            self._stuck_cycles += 1
            if self._stuck_cycles > self.enable_timeout_cycles and not self._stuck_reported:
                self._stuck_reported = True
                self._emit(AxisEventKind.ENABLE_REFUSED,
                           f"drive stays in {state.name} for {self._stuck_cycles - 1} cycles "
                           f"after {command.value}")
        return controlword(command)

    def _quick_stop_word(self, state: Cia402State) -> int:
        if state is S.OPERATION_ENABLED:
            return controlword(Command.QUICK_STOP)
        if state is S.QUICK_STOP_ACTIVE:
            self._qs_cycles += 1
            halted = bool(self.statusword & StatusBit.TARGET_REACHED)
            if halted or self._qs_cycles > self.quick_stop_hold_cycles:
                return controlword(Command.DISABLE_VOLTAGE)
            return controlword(Command.QUICK_STOP)
        return controlword(Command.DISABLE_VOLTAGE)

    def _fault_word(self) -> int:
        base = controlword(Command.DISABLE_VOLTAGE)
        if not self._ack_pending:
            return base
        if self.last_controlword & ControlBit.FAULT_RESET:
            # Bit 7 acts on its rising edge: clear it for one cycle before trying again.
            return base
        if self._reset_edges >= self.fault_reset_attempts:
            self._ack_pending = False
            self._emit(AxisEventKind.FAULT_RESET_FAILED,
                       f"drive stays in FAULT after {self._reset_edges} fault resets")
            return base
        self._reset_edges += 1
        return controlword(Command.FAULT_RESET)

    def _emit(self, kind: AxisEventKind, text: str) -> None:
        self._events.append(AxisEvent(kind, f"{self.name}: {text}", _SEVERITY[kind]))
