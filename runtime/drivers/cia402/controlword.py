"""CiA 402 controlword commands: the documented bit patterns and their decoding."""

from __future__ import annotations

from enum import Enum, IntFlag


class ControlBit(IntFlag):
    """Bits of the controlword 0x6040 (CiA 402-2)."""

    SWITCH_ON = 1 << 0
    ENABLE_VOLTAGE = 1 << 1
    QUICK_STOP = 1 << 2
    """Active low: 0 requests a quick stop."""
    ENABLE_OPERATION = 1 << 3
    OPERATION_MODE_SPECIFIC_4 = 1 << 4
    """Homing mode: homing operation start (rising edge starts, 0 interrupts)."""
    FAULT_RESET = 1 << 7
    """Acts on its rising edge only."""
    HALT = 1 << 8


class Command(Enum):
    """Device-control commands of the CiA 402 state machine."""

    SHUTDOWN = "shutdown"
    SWITCH_ON = "switch_on"
    ENABLE_OPERATION = "enable_operation"
    DISABLE_VOLTAGE = "disable_voltage"
    QUICK_STOP = "quick_stop"
    DISABLE_OPERATION = "disable_operation"
    FAULT_RESET = "fault_reset"


# (mask, value) of each command in CiA 402-2 table "device control commands". Bits
# outside the mask are free; the master sends them as 0.
COMMAND_PATTERNS: dict[Command, tuple[int, int]] = {
    Command.SHUTDOWN: (0x0087, 0x0006),
    Command.SWITCH_ON: (0x008F, 0x0007),
    Command.ENABLE_OPERATION: (0x008F, 0x000F),
    Command.DISABLE_VOLTAGE: (0x0082, 0x0000),
    Command.QUICK_STOP: (0x0086, 0x0002),
    Command.DISABLE_OPERATION: (0x008F, 0x0007),
    Command.FAULT_RESET: (0x0080, 0x0080),
}


def controlword(command: Command) -> int:
    """The controlword that sends ``command`` (free bits 0, halt off).

    ``FAULT_RESET`` gives the word with bit 7 set; the drive acts on the 0 -> 1 edge,
    so the previous word sent must have had bit 7 clear.
    """
    return COMMAND_PATTERNS[command][1]


def decode_command(word: int) -> Command:
    """The state-machine command a controlword carries, ignoring the fault-reset bit.

    Switch-on and disable-operation share a pattern; this returns ``SWITCH_ON``, which
    the drive interprets by its state (transition 3 or 5).

    Parameters
    ----------
    word
        Value of 0x6040 (UINT16).
    """
    if not word & ControlBit.ENABLE_VOLTAGE:
        return Command.DISABLE_VOLTAGE
    if not word & ControlBit.QUICK_STOP:
        return Command.QUICK_STOP
    if not word & ControlBit.SWITCH_ON:
        return Command.SHUTDOWN
    if word & ControlBit.ENABLE_OPERATION:
        return Command.ENABLE_OPERATION
    return Command.SWITCH_ON


def is_fault_reset_edge(previous_word: int, word: int) -> bool:
    """True when bit 7 rose from ``previous_word`` to ``word``."""
    return bool(word & ControlBit.FAULT_RESET) and not previous_word & ControlBit.FAULT_RESET
