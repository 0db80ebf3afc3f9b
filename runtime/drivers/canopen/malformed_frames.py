"""Counters of malformed or unexpected CAN frames of one node (hostile or broken senders)."""

from __future__ import annotations

from enum import Enum


class FrameProblem(Enum):
    """Why a frame was not used (value: the name in the status)."""

    EMCY_TOO_SHORT = "emcy_too_short"
    """EMCY with fewer than the 3 mandatory bytes (error code, error register)."""
    HEARTBEAT_LENGTH = "heartbeat_length"
    """Heartbeat whose data is not exactly one byte."""
    HEARTBEAT_STATE = "heartbeat_state"
    """Heartbeat whose state byte is no NMT state."""
    SDO_UNSOLICITED = "sdo_unsolicited"
    """SDO response while no transfer is under way (stale or foreign): dropped."""
    PDO_LENGTH = "pdo_length"
    """TPDO shorter than its mapping."""


class MalformedFrames:
    """Per-problem counts of one node; the receive thread counts, the cycle reads.

    Not locked: each counter is written by the receive thread only and read as a
    whole ``int`` by the cycle, which a torn read cannot produce in CPython.
    """

    def __init__(self) -> None:
        self.counts: dict[FrameProblem, int] = {p: 0 for p in FrameProblem}
        self.seen_total = 0
        """Total at the last cycle that looked (cycle thread)."""
        self.warned = False
        """A WARNING was raised since the last acknowledge (cycle thread)."""

    def count(self, problem: FrameProblem) -> None:
        """One more frame with ``problem``."""
        self.counts[problem] += 1

    @property
    def total(self) -> int:
        """Every malformed frame so far."""
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, int]:
        """Non-zero counts by problem name, for the status."""
        return {p.value: n for p, n in self.counts.items() if n}
