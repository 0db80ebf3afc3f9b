"""The CiA 402 power state machine states and their decoding from the statusword."""

from __future__ import annotations

from enum import Enum, IntFlag


class Cia402State(Enum):
    """States of the CiA 402 power state machine (values are the process-image code)."""

    NOT_READY_TO_SWITCH_ON = 0
    SWITCH_ON_DISABLED = 1
    READY_TO_SWITCH_ON = 2
    SWITCHED_ON = 3
    OPERATION_ENABLED = 4
    QUICK_STOP_ACTIVE = 5
    FAULT_REACTION_ACTIVE = 6
    FAULT = 7


UNKNOWN_STATE_CODE = -1
"""Process-image ``state`` value when the statusword matches no documented pattern."""


class StatusBit(IntFlag):
    """Bits of the statusword 0x6041 (CiA 402-2)."""

    READY_TO_SWITCH_ON = 1 << 0
    SWITCHED_ON = 1 << 1
    OPERATION_ENABLED = 1 << 2
    FAULT = 1 << 3
    VOLTAGE_ENABLED = 1 << 4
    QUICK_STOP = 1 << 5
    SWITCH_ON_DISABLED = 1 << 6
    WARNING = 1 << 7
    REMOTE = 1 << 9
    TARGET_REACHED = 1 << 10
    INTERNAL_LIMIT_ACTIVE = 1 << 11
    OPERATION_MODE_SPECIFIC_12 = 1 << 12
    """In CSP: the drive follows the target (1) or ignores it (0)."""
    OPERATION_MODE_SPECIFIC_13 = 1 << 13
    """In CSP and PP: following error."""


FOLLOWING_ERROR_BIT = StatusBit.OPERATION_MODE_SPECIFIC_13
TARGET_FOLLOWED_BIT = StatusBit.OPERATION_MODE_SPECIFIC_12

# (mask, value) of the documented statusword patterns; the order does not matter
# because the patterns are disjoint.
STATE_PATTERNS: dict[Cia402State, tuple[int, int]] = {
    Cia402State.NOT_READY_TO_SWITCH_ON: (0x004F, 0x0000),
    Cia402State.SWITCH_ON_DISABLED: (0x004F, 0x0040),
    Cia402State.READY_TO_SWITCH_ON: (0x006F, 0x0021),
    Cia402State.SWITCHED_ON: (0x006F, 0x0023),
    Cia402State.OPERATION_ENABLED: (0x006F, 0x0027),
    Cia402State.QUICK_STOP_ACTIVE: (0x006F, 0x0007),
    Cia402State.FAULT_REACTION_ACTIVE: (0x004F, 0x000F),
    Cia402State.FAULT: (0x004F, 0x0008),
}


def decode_state(statusword: int) -> Cia402State | None:
    """The state a statusword reports.

    Parameters
    ----------
    statusword
        Value of 0x6041 (UINT16).

    Returns
    -------
    Cia402State or None
        None when the low bits match no documented pattern (e.g. 0x0001).
    """
    for state, (mask, value) in STATE_PATTERNS.items():
        if statusword & mask == value:
            return state
    return None


def state_statusword_bits(state: Cia402State) -> int:
    """The pattern bits (bits 0-3, 5, 6) a drive sets to report ``state``."""
    return STATE_PATTERNS[state][1]


def state_code(state: Cia402State | None) -> int:
    """Process-image code of a state (``-1`` for an undecodable statusword)."""
    return UNKNOWN_STATE_CODE if state is None else state.value
