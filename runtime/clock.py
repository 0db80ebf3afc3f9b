"""Clocks: the real monotonic clock and a deterministic virtual clock.

A project runs unchanged on either. The scheduler asks the clock for the time and to
wait until the next absolute deadline; the virtual clock simply jumps there, so a run
goes as fast as the work allows and gives the same result every time.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod


class Clock(ABC):
    """Time source of the scheduler, in seconds since the clock's start."""

    is_virtual: bool = False

    @abstractmethod
    def now(self) -> float:
        """Current time (s) since start."""

    @abstractmethod
    def sleep_until(self, deadline_s: float) -> None:
        """Return at, or as soon as possible after, ``deadline_s``."""


class RealClock(Clock):
    """The OS monotonic clock with sleep-then-spin waiting.

    Parameters
    ----------
    spin_s
        The last part of each wait (s) is spent spinning on the clock instead of
        sleeping, because a sleep on a loaded VM may return milliseconds late. 0 turns
        spinning off (saves a core on a shared machine).
    """

    is_virtual = False

    def __init__(self, spin_s: float = 0.0002) -> None:
        self.spin_s = spin_s
        self._t0 = time.perf_counter()

    def now(self) -> float:
        return time.perf_counter() - self._t0

    def sleep_until(self, deadline_s: float) -> None:
        remaining = deadline_s - self.now()
        if remaining > self.spin_s:
            time.sleep(remaining - self.spin_s)
        while self.now() < deadline_s:
            pass


class VirtualClock(Clock):
    """A deterministic clock that jumps to each deadline.

    Time is kept as an integer count of nanoseconds so that 10 ms steps never
    accumulate floating-point drift over long runs.
    """

    is_virtual = True

    def __init__(self, start_s: float = 0.0) -> None:
        self._ns = round(start_s * 1e9)

    def now(self) -> float:
        return self._ns * 1e-9

    def sleep_until(self, deadline_s: float) -> None:
        target = round(deadline_s * 1e9)
        if target > self._ns:
            self._ns = target

    def advance(self, dt_s: float) -> None:
        """Move time forward by ``dt_s`` (tests)."""
        self._ns += round(dt_s * 1e9)
