"""Quality of the data a Modbus link delivers: GOOD, then STALE, then BAD, and back.

A missed answer marks the data STALE (the last values are kept); once no good answer
arrived for ``stale_after_s`` (PLC clock) or for ``bad_after_misses`` consecutive
cycles, it is BAD and one fault is raised. The next good answer makes it GOOD and
raises one recovery. Faults are events, not levels: one per loss, not one per cycle.
"""

from __future__ import annotations

from enum import Enum

from runtime.drivers.modbus.link import Failure
from runtime.process_image import Quality


class HealthEvent(Enum):
    """What changed at this cycle, for the driver to report."""

    NONE = "none"
    LOST = "lost"
    """The data just became BAD: report an ERROR fault."""
    RECOVERED = "recovered"
    """Good data again after a loss: report INFO."""


FAULT_CODES: dict[Failure, str] = {
    Failure.TIMEOUT: "modbus_timeout",
    Failure.BUSY: "modbus_timeout",
    Failure.DISCONNECTED: "modbus_timeout",
    Failure.EXCEPTION: "modbus_exception",
    Failure.PROTOCOL: "modbus_protocol",
}
"""Fault code reported for the failure that made the data BAD."""


class LinkHealth:
    """Tracks quality on the PLC clock.

    Parameters
    ----------
    stale_after_s
        Age of the last good data (s) beyond which it is BAD.
    bad_after_misses
        Consecutive missed cycles after which it is BAD regardless of age
        (None: age only).
    start_s
        PLC clock time (s) counted as the last good data before the first answer.
    """

    def __init__(
        self, stale_after_s: float, bad_after_misses: int | None = None, start_s: float = 0.0
    ) -> None:
        self.stale_after_s = stale_after_s
        self.bad_after_misses = bad_after_misses
        self.last_good_s = start_s
        self.misses = 0
        self.quality = Quality.GOOD
        self.lost = False
        self.last_failure: Failure | None = None
        self.last_message = ""

    def restart(self, now_s: float) -> None:
        """Count ``now_s`` as the time of the last good data (after open)."""
        self.last_good_s = now_s
        self.misses = 0

    def good(self, now_s: float) -> HealthEvent:
        """A good answer arrived at ``now_s``."""
        self.last_good_s = now_s
        self.misses = 0
        self.quality = Quality.GOOD
        if self.lost:
            self.lost = False
            return HealthEvent.RECOVERED
        return HealthEvent.NONE

    def late(self, now_s: float, message: str) -> HealthEvent:
        """The answer for the cycle at ``now_s`` is still on its way: not a miss (it may
        yet come), but the data is STALE, and BAD once it is too old."""
        self.last_message = message
        if now_s - self.last_good_s >= self.stale_after_s:
            self.last_failure = Failure.TIMEOUT
            self.quality = Quality.BAD
            if not self.lost:
                self.lost = True
                return HealthEvent.LOST
            return HealthEvent.NONE
        if self.quality is Quality.GOOD:
            self.quality = Quality.STALE
        return HealthEvent.NONE

    def missed(self, now_s: float, failure: Failure, message: str) -> HealthEvent:
        """No usable answer for the cycle at ``now_s``."""
        self.misses += 1
        self.last_failure = failure
        self.last_message = message
        too_old = now_s - self.last_good_s >= self.stale_after_s
        too_many = self.bad_after_misses is not None and self.misses >= self.bad_after_misses
        # A reply to another request (function, unit, transaction, length) is no late
        # data that may still come right: the device or the line is wrong.
        wrong = failure is Failure.PROTOCOL
        if too_old or too_many or wrong:
            self.quality = Quality.BAD
            if not self.lost:
                self.lost = True
                return HealthEvent.LOST
            return HealthEvent.NONE
        self.quality = Quality.STALE
        return HealthEvent.NONE
