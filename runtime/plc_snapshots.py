"""The snapshots of a PLC: immutable copies of its image for readers off the cycle.

The cycle thread makes one every ``snapshot_interval_s`` (:meth:`SnapshotPublisher.publish`):
the process image's values and the scalar block parameters, with the PLC time and the
first task's cycle count. Readers (the HMI, OPC UA, the Modbus server) take the latest
(:attr:`SnapshotPublisher.latest`) or are handed each one (a sink, e.g. one copy into
shared memory for the communication process).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from runtime.faults import Fault, Severity
from runtime.operator_access import OperatorAccess
from runtime.process_image import ProcessImage
from runtime.task import Task


class SnapshotValues(dict[str, tuple[Any, int, float]]):
    """A snapshot's ``{name: (value, quality, timestamp_s)}``, with the names forced at
    the boundary it was taken (:attr:`forced`): a reader that marks forced values
    takes the marks from here, not from a status sampled at another moment, so a mark
    never comes a snapshot before or after its value. Pickles with them (the
    communication process reads snapshots from shared memory)."""

    forced: tuple[str, ...] = ()


Snapshot = tuple[float, int, dict[str, tuple[Any, int, float]]]
"""(time_s, cycle, {name: (value, quality, timestamp_s)}); the mapping is a
:class:`SnapshotValues` when a PLC made it."""


class SnapshotPublisher:
    """Makes and publishes the snapshots of one PLC.

    Parameters
    ----------
    image
        The process image.
    tasks
        The tasks; the first one's cycle count is the snapshot's cycle.
    access
        The block parameters a snapshot holds (:meth:`OperatorAccess.scalar_params`).
    report
        Where a sink that raised is reported.
    forced
        The names forced in the image now (:meth:`runtime.forcing.ForceTable.applied`).
    """

    def __init__(self, image: ProcessImage, tasks: list[Task], access: OperatorAccess,
                 report: Callable[[Fault], None],
                 forced: Callable[[], tuple[str, ...]] = tuple) -> None:
        self.image = image
        self._forced = forced
        self.tasks = tasks
        self.access = access
        self._report = report
        self.latest: Snapshot = (0.0, 0, {})
        """The last published snapshot."""
        self.last_s = -1e9
        """PLC time (s) of the last published snapshot."""
        self.last_wall_s = -1e9
        """Perf-counter time (s) the last publication ended."""
        self._sinks: list[Callable[[Snapshot], object]] = []

    def add_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Call ``sink(snapshot)`` on the cycle thread each time a snapshot is published.

        A sink must be quick and must not block (e.g. one copy into shared memory); one
        that raises is reported as a WARNING fault and removed, the cycle goes on.
        """
        self._sinks = [*self._sinks, sink]

    def remove_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Stop calling ``sink`` (thread-safe; unknown sinks are ignored)."""
        self._sinks = [s for s in self._sinks if s != sink]

    def make(self, time_s: float) -> Snapshot:
        """A fresh snapshot at PLC time ``time_s`` (s), not published."""
        values = SnapshotValues(self.image.snapshot())
        values.forced = self._forced()
        for key, block, pname in self.access.scalar_params():
            values[key] = (block.__dict__[pname], 0, time_s)
        cycles = self.tasks[0].cycles if self.tasks else 0
        return (time_s, cycles, values)

    def publish(self, time_s: float) -> None:
        """Make the snapshot of PLC time ``time_s`` (s) the latest and hand it to the
        sinks (cycle thread)."""
        snapshot = self.latest = self.make(time_s)
        self.last_s = time_s
        for sink in self._sinks:
            try:
                sink(snapshot)
            except Exception as err:  # a reader's problem must not stop the machine
                self.remove_sink(sink)
                self._report(Fault("snapshot", "sink_failed",
                                   f"snapshot sink {sink!r} removed: {err}",
                                   Severity.WARNING, time_s))
        self.last_wall_s = time.perf_counter()
