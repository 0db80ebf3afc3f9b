"""Background Python work in the PLC's process, run only while the cycle thread is idle.

In CPython the threads of a process share one interpreter lock. A thread that runs
Python for a while (an online change loading and compiling a project: a few hundred
ms) makes the cycle thread, and the bus threads it waits on, wait for the lock at each
wake-up, up to the switch interval each time, many times a cycle: on the capsule
machine every cycle of the preparation overran. The cycle thread tells the gate when
a tick's work starts and when it sleeps until the next tick; a background thread
inside :meth:`CycleGate.background` checks the gate at every Python call it makes (a
profile hook of that thread only) and, while a tick runs or the next one is less than
``margin_s`` away, blocks on an event (the lock released) until the tick is done.
On the virtual clock nothing waits: the gate stays open.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from types import FrameType
from typing import Any

MARGIN_S = 0.0015
"""The background thread stops this long before the next tick (s): its current
Python call (a C function cannot be interrupted) must end before the tick starts."""
MAX_WAIT_S = 0.05
"""Longest single wait for the cycle to go idle (s); then it checks again."""


class CycleGate:
    """The cycle thread's busy/idle state, for background threads to keep out of.

    Parameters
    ----------
    margin_s
        Idle time kept free before each tick (s).
    """

    def __init__(self, margin_s: float = MARGIN_S) -> None:
        self.margin_s = margin_s
        self.enabled = False
        """Set by the PLC's real-clock run; while False the gate never waits."""
        self._busy = False
        self._idle_until = 0.0
        self._idle = threading.Event()
        self._idle.set()
        self.waits = 0
        """Times a background thread waited for the cycle (counted, for the bench)."""
        self.longest_stretch_s = 0.0
        """Longest time between two checks of the last :meth:`background` run outside its
        waits (s): an upper bound of its longest step the gate could not interrupt (a
        single C call), the thread's time off the CPU included."""

    # -- cycle thread -------------------------------------------------------------------

    def tick_starts(self) -> None:
        """The cycle thread begins a tick's work."""
        self._busy = True
        self._idle.clear()

    def idle_until(self, next_tick_perf_s: float) -> None:
        """The cycle thread sleeps until ``next_tick_perf_s`` (``time.perf_counter``)."""
        self._idle_until = next_tick_perf_s - self.margin_s
        self._busy = False
        self._idle.set()

    def close(self) -> None:
        """The cycle stopped: open the gate for good (until the next run)."""
        self.enabled = False
        self._busy = False
        self._idle.set()

    # -- background threads ----------------------------------------------------------

    def wait_for_idle(self) -> None:
        """Return once the cycle thread is idle with time to spare (background thread)."""
        perf = time.perf_counter
        while self.enabled and (self._busy or perf() >= self._idle_until):
            self.waits += 1
            if not self._busy:
                # The next tick is near: let it start, then wait for its end.
                self._idle.clear()
            self._idle.wait(MAX_WAIT_S)

    @contextlib.contextmanager
    def background(self) -> Iterator[None]:
        """Run the calling thread's Python only in the cycle's idle time."""
        previous = sys.getprofile()
        perf = time.perf_counter
        self.longest_stretch_s = 0.0
        last = [perf()]

        def hook(frame: FrameType, event: str, arg: Any) -> None:
            now = perf()
            if now - last[0] > self.longest_stretch_s:
                self.longest_stretch_s = now - last[0]
            if self.enabled and (self._busy or now >= self._idle_until):
                self.wait_for_idle()
                now = perf()
            last[0] = now

        sys.setprofile(hook)
        try:
            yield
        finally:
            sys.setprofile(previous)
