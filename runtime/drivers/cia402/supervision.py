"""The master-side supervision of one CiA 402 drive, the same on every bus.

One rule set for the CANopen master and the Modbus drives:

- an axis event of severity ERROR or worse (enable refused, following error, drive
  fault...) latches ``axis_fault`` until the operator acknowledges;
- the safe state quick-stops the drive and latches the quick stop until the drive is
  disabled (SWITCH ON DISABLED) or faulted; it also *inhibits* enabling: the drive is
  enabled again only after its own enable request has dropped (the operator's STOP,
  then START) or after an acknowledge;
- a drive whose communication is lost is quick-stopped (the words may not reach it,
  but the first one that does is safe);
- until the drive reports OPERATION ENABLED the target follows the actual position,
  so that enabling never makes it jump;
- a rising edge of the drive's ``fault_reset`` variable acknowledges this drive alone
  (what ``MC_Reset`` of an axis on it sends);
- the drive's ``control_bits`` (bits 4, 5, 6, 8: a profile position set-point
  handshake, halt) are added to the Enable operation word, never to another;
- a drive that a PLCopen axis owns (:meth:`DriveSupervision.hand_faults_to_axis`)
  reports the errors the drive itself signals in its statusword (Fault, following
  error bit 13, a fault that a reset does not clear) as WARNINGs: its axis goes to
  ErrorStop on them and the program reacts (``MC_ReadStatus``, ``MC_Stop`` of the
  other axes), while the drive performs its own fault reaction. Lost communication
  and a refused enable stay ERRORs: the PLC cannot know that drive stopped.
"""

from __future__ import annotations

from runtime.drivers.cia402.axis import AxisEvent, AxisEventKind, Cia402Axis
from runtime.drivers.cia402.controlword import Command, controlword
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State
from runtime.faults import Severity

_DISABLED = (Cia402State.SWITCH_ON_DISABLED, Cia402State.FAULT)
_ENABLE_OPERATION = controlword(Command.ENABLE_OPERATION)
MODE_SPECIFIC_BITS = 0x0170
"""Controlword bits 4, 5, 6 and 8 that the program's ``control_bits`` may set (profile
position: new set-point, change set immediately, relative, halt), only on the Enable
operation word."""

AXIS_HANDLED_EVENTS = frozenset({AxisEventKind.DRIVE_FAULT, AxisEventKind.FOLLOWING_ERROR,
                                 AxisEventKind.FAULT_RESET_FAILED})
"""What the drive signals itself and a PLCopen axis owning it reacts to (ErrorStop;
``MC_Reset`` failing with RESET_FAILED): WARNINGs then, not the PLC's ERROR."""


class DriveSupervision:
    """Enable, quick stop, inhibit and fault latching of one drive.

    Parameters
    ----------
    name
        Axis name for messages (``<device>.<drive>``).
    roles
        The drive's role variables (``enable``, ``fault_reset`` and
        ``target_position`` are read).
    enable_timeout_cycles
        Cycles one enable step may take before ``enable_refused``.
    csp
        Cyclic synchronous position: following errors are supervised.
    """

    def __init__(self, name: str, roles: DriveVariables, enable_timeout_cycles: int,
                 csp: bool = True) -> None:
        self.axis = Cia402Axis(name, enable_timeout_cycles=enable_timeout_cycles, csp=csp)
        self.roles = roles
        self.axis_fault = False
        self.quick_stop = False
        self.inhibited = False
        self._ack = False
        self._reset_request = False
        self._events: list[AxisEvent] = []
        self.owner: str | None = None
        """The PLCopen axis that owns the drive (None: the PLC reacts to its faults)."""

    def hand_faults_to_axis(self, axis: str) -> None:
        """From now on the drive's own faults (:data:`AXIS_HANDLED_EVENTS`) are the
        reaction of PLCopen axis ``axis`` (its ErrorStop), reported as WARNINGs."""
        self.owner = axis

    @property
    def name(self) -> str:
        """The axis name."""
        return self.axis.name

    def enter_safe_state(self) -> None:
        """Quick stop from the next step on; inhibit enabling until enable drops."""
        self.quick_stop = True
        self.inhibited = True

    def acknowledge(self) -> None:
        """Operator acknowledge: fault reset at the next step, faults and inhibit cleared."""
        self._ack = True
        self.axis_fault = False
        self.inhibited = False

    def step(self, statusword: int | None, comm_lost: bool = False) -> int:
        """The controlword of this cycle from the latched statusword (None: none fresh)."""
        reset_request = bool(self.roles.fault_reset.value)
        if reset_request and not self._reset_request:
            self.acknowledge()
        self._reset_request = reset_request
        requested = bool(self.roles.enable.value)
        if not requested:
            self.inhibited = False
        enable = requested and not self.inhibited and not self.quick_stop and not comm_lost
        ack, self._ack = self._ack, False
        word = self.axis.step(statusword, enable, quick_stop=self.quick_stop or comm_lost,
                              acknowledge=ack)
        if word == _ENABLE_OPERATION:
            word |= int(self.roles.control_bits.value or 0) & MODE_SPECIFIC_BITS
        for event in self.axis.take_events():
            if self.owner is not None and event.kind in AXIS_HANDLED_EVENTS:
                event = AxisEvent(event.kind, f"{event.message} (axis {self.owner} in "
                                  "ErrorStop; the PLC runs on)", Severity.WARNING)
            if event.severity >= Severity.ERROR:
                self.axis_fault = True
            self._events.append(event)
        if self.quick_stop and self.axis.state in _DISABLED:
            self.quick_stop = False
        return word

    def take_events(self) -> list[AxisEvent]:
        """Events of the steps since the last call, for the driver to report."""
        events, self._events = self._events, []
        return events

    def target(self, position_actual: int) -> int:
        """The target to send: the program's once enabled, else the actual position."""
        if self.axis.operation_enabled and not self.quick_stop:
            return int(self.roles.target_position.value)
        return position_actual
