"""Faults: what went wrong, where, and how bad it is."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class Severity(IntEnum):
    """How the PLC reacts to a fault."""

    INFO = 0
    """Logged only."""
    WARNING = 1
    """Logged and shown; the machine keeps running."""
    ERROR = 2
    """The PLC goes to ERROR: outputs to their safe values, drives quick-stopped."""


@dataclass
class Fault:
    """One fault event.

    Attributes
    ----------
    source
        Device, task or block name that raised it.
    code
        Short machine-readable code, e.g. ``heartbeat_lost`` or ``EMCY 0x8611``.
    message
        Human-readable text.
    severity
        Reaction class.
    time_s
        PLC clock time (s) at detection.
    cycle
        Task cycle count at detection, when known.
    acknowledged
        Set by ``ack``.
    """

    source: str
    code: str
    message: str
    severity: Severity = Severity.ERROR
    time_s: float = 0.0
    cycle: int = 0
    acknowledged: bool = False

    def as_dict(self) -> dict[str, object]:
        """JSON-friendly form for reports and the HMI."""
        return {
            "source": self.source,
            "code": self.code,
            "message": self.message,
            "severity": self.severity.name,
            "time_s": round(self.time_s, 6),
            "cycle": self.cycle,
            "acknowledged": self.acknowledged,
        }
