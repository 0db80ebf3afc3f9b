"""Snapshot sinks: called on the cycle thread with each published snapshot; one that
raises is removed and reported, and the machine runs on."""

from __future__ import annotations

from typing import Any

from runtime.address import Area
from runtime.clock import VirtualClock
from runtime.faults import Severity
from runtime.iec_types import IecType
from runtime.plc import Plc, PlcSettings, Snapshot
from runtime.process_image import ProcessImage, Variable
from runtime.task import Task, TaskConfig


def _plc() -> Plc:
    image = ProcessImage()
    image.add(Variable("n", Area.MEMORY, IecType.DINT))
    task = Task(TaskConfig("main", 0.010), [], [], lambda f: None)
    return Plc(image, [task], [], PlcSettings(snapshot_interval_s=0.05), VirtualClock())


class Writer:
    def __init__(self) -> None:
        self.got: list[Snapshot] = []

    def publish(self, snapshot: Snapshot) -> None:
        self.got.append(snapshot)


def test_sinks_get_every_published_snapshot_and_leave_when_removed() -> None:
    plc = _plc()
    writer = Writer()
    plc.add_snapshot_sink(writer.publish)
    plc.run(0.2)
    assert len(writer.got) >= 2  # the first cycle and the end of the run, at least
    assert writer.got[-1] is plc.snapshot()
    assert set(writer.got[-1][2]) == {"n"}
    seen = len(writer.got)
    plc.remove_snapshot_sink(writer.publish)  # a new bound method, equal to the first
    plc.run(0.2)
    assert len(writer.got) == seen
    plc.close()


def test_a_failing_sink_is_removed_and_reported_as_a_warning() -> None:
    plc = _plc()
    calls: list[Any] = []

    def broken(snapshot: Snapshot) -> None:
        calls.append(snapshot)
        raise OSError("shared memory gone")

    plc.add_snapshot_sink(broken)
    plc.run(0.3)
    assert len(calls) == 1
    faults = [f for f in plc.faults if f.code == "sink_failed"]
    assert len(faults) == 1 and faults[0].severity is Severity.WARNING
    assert "shared memory gone" in faults[0].message
    assert plc.state.value == "RUN"
    plc.close()
