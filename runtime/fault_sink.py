"""The one path every fault takes to the PLC.

The PLC's builder makes one :class:`FaultSink` first and hands its :meth:`report`
to every driver, task and block (through the task's cycle context) as they are
constructed; the PLC drains it at each cycle boundary. Nothing is rewired afterwards,
so a component built with the sink can never report into the void.
"""

from __future__ import annotations

import collections

from runtime.faults import Fault


class FaultSink:
    """A thread-safe queue of faults, filled from anywhere, drained by the cycle thread.

    ``collections.deque.append`` and ``popleft`` are atomic in CPython, so drivers'
    I/O threads, the HMI's request thread and the cycle thread may all report without
    a lock.
    """

    def __init__(self) -> None:
        self._queue: collections.deque[Fault] = collections.deque()

    def report(self, fault: Fault) -> None:
        """Queue a fault; it is handled at the next cycle boundary."""
        self._queue.append(fault)

    def drain(self) -> list[Fault]:
        """Every fault queued so far, oldest first, leaving the queue empty."""
        out: list[Fault] = []
        queue = self._queue
        while queue:
            out.append(queue.popleft())
        return out

    def __len__(self) -> int:
        return len(self._queue)
