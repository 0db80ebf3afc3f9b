"""The documented transitions of the CiA 402 power state machine (drive side).

Used by simulated drives and by tests; a master only needs :mod:`.axis`.
"""

from __future__ import annotations

from dataclasses import dataclass

from runtime.drivers.cia402.controlword import Command
from runtime.drivers.cia402.state import Cia402State

S = Cia402State


@dataclass(frozen=True)
class Transition:
    """One numbered transition of CiA 402-2 figure "state machine"."""

    number: int
    source: Cia402State
    command: Command
    target: Cia402State


# Commanded transitions. Transitions 0, 1 (power-up), 12 (quick stop complete, when the
# quick-stop option code says so), 13 (fault) and 14 (fault reaction complete) are
# internal to the drive and not listed here. "3+4" is the combined switch-on + enable.
COMMANDED_TRANSITIONS: tuple[Transition, ...] = (
    Transition(2, S.SWITCH_ON_DISABLED, Command.SHUTDOWN, S.READY_TO_SWITCH_ON),
    Transition(3, S.READY_TO_SWITCH_ON, Command.SWITCH_ON, S.SWITCHED_ON),
    Transition(34, S.READY_TO_SWITCH_ON, Command.ENABLE_OPERATION, S.OPERATION_ENABLED),
    Transition(4, S.SWITCHED_ON, Command.ENABLE_OPERATION, S.OPERATION_ENABLED),
    Transition(5, S.OPERATION_ENABLED, Command.DISABLE_OPERATION, S.SWITCHED_ON),
    Transition(6, S.SWITCHED_ON, Command.SHUTDOWN, S.READY_TO_SWITCH_ON),
    Transition(7, S.READY_TO_SWITCH_ON, Command.DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    Transition(7, S.READY_TO_SWITCH_ON, Command.QUICK_STOP, S.SWITCH_ON_DISABLED),
    Transition(8, S.OPERATION_ENABLED, Command.SHUTDOWN, S.READY_TO_SWITCH_ON),
    Transition(9, S.OPERATION_ENABLED, Command.DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    Transition(10, S.SWITCHED_ON, Command.DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    Transition(10, S.SWITCHED_ON, Command.QUICK_STOP, S.SWITCH_ON_DISABLED),
    Transition(11, S.OPERATION_ENABLED, Command.QUICK_STOP, S.QUICK_STOP_ACTIVE),
    Transition(12, S.QUICK_STOP_ACTIVE, Command.DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    Transition(15, S.FAULT, Command.FAULT_RESET, S.SWITCH_ON_DISABLED),
)

_TABLE: dict[tuple[Cia402State, Command], Transition] = {
    (t.source, t.command): t for t in COMMANDED_TRANSITIONS
}


def commanded_transition(state: Cia402State, command: Command) -> Transition | None:
    """The transition ``command`` triggers in ``state``, or None when it stays.

    ``DISABLE_OPERATION`` and ``SWITCH_ON`` share one controlword pattern, so either
    name is accepted for transitions 3 and 5.
    """
    found = _TABLE.get((state, command))
    if found is not None:
        return found
    alias = {Command.SWITCH_ON: Command.DISABLE_OPERATION,
             Command.DISABLE_OPERATION: Command.SWITCH_ON}.get(command)
    return None if alias is None else _TABLE.get((state, alias))
