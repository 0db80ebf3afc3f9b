"""Real-time scheduling: what is asked, what is granted, and that it is all undone.

The outcome depends on the host's privileges (root or CAP_SYS_NICE grant
SCHED_FIFO); each test checks the granted branch and the refused branch exactly, so
it holds either way. The runs use a virtual clock that presents itself as real, so
nothing sleeps.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterator

import pytest

from runtime.clock import VirtualClock
from runtime.drivers.base import Driver
from runtime.plc import Plc, PlcSettings
from runtime.process_image import ProcessImage
from runtime.realtime import RealtimeSettings, apply_realtime, release_realtime
from runtime.task import Task, TaskConfig


def _fifo_allowed() -> bool:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (OSError, AttributeError):
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


class RealLookingClock(VirtualClock):
    """Jumps to deadlines like the virtual clock, but counts as the real clock."""

    is_virtual = False


class ThreadedDriver(Driver):
    """A driver that starts an I/O thread at open, as the bus drivers do."""

    kind = "threaded"

    def __init__(self, image: ProcessImage) -> None:
        super().__init__("threaded", {}, image, lambda f: None)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._stop.wait, name="threaded-rx", daemon=True)
        self.policy_seen: int | None = None

    def open(self) -> None:
        self.thread.start()

    def read_inputs(self, now_s: float) -> None:
        tid = self.thread.native_id
        assert tid is not None
        self.policy_seen = os.sched_getscheduler(tid) & ~os.SCHED_RESET_ON_FORK

    def write_outputs(self, now_s: float) -> None:
        pass

    def close(self) -> None:
        self._stop.set()
        self.thread.join(5.0)


@pytest.fixture
def keep_switch_interval() -> Iterator[float]:
    before = sys.getswitchinterval()
    yield before
    sys.setswitchinterval(before)


def test_virtual_clock_changes_nothing(keep_switch_interval: float) -> None:
    report = apply_realtime(RealtimeSettings(gc_freeze=False), real_time=False)
    assert not report.sched_fifo and report.priority == 0
    assert report.messages == ["SCHED_FIFO not used on the virtual clock"]
    assert sys.getswitchinterval() == keep_switch_interval
    assert os.sched_getscheduler(0) == os.SCHED_OTHER


def test_real_clock_grants_or_says_why_and_release_undoes_it(
        keep_switch_interval: float) -> None:
    allowed = _fifo_allowed()
    settings = RealtimeSettings(priority=7, gc_freeze=False, switch_interval_ms=0.25)
    report = apply_realtime(settings, real_time=True)
    try:
        assert sys.getswitchinterval() == pytest.approx(0.25e-3)
        assert report.as_dict()["switch_interval_ms"] == pytest.approx(0.25)
        assert report.sched_fifo is allowed
        if allowed:
            assert os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK == os.SCHED_FIFO
            assert os.sched_getparam(0).sched_priority == 7 and report.priority == 7
        else:
            assert report.priority == 0
            assert any("SCHED_FIFO not granted" in m for m in report.messages)
    finally:
        release_realtime(report)
    assert os.sched_getscheduler(0) == os.SCHED_OTHER
    assert sys.getswitchinterval() == keep_switch_interval
    release_realtime(report)  # idempotent


def test_plc_schedules_the_drivers_io_threads_with_the_cycle(
        keep_switch_interval: float) -> None:
    allowed = _fifo_allowed()
    image = ProcessImage()
    driver = ThreadedDriver(image)
    task = Task(TaskConfig("main", 0.010), [driver], [], lambda f: None)
    settings = PlcSettings(realtime=RealtimeSettings(priority=3, gc_freeze=False))
    plc = Plc(image, [task], [driver], settings, RealLookingClock())
    bystander = threading.Event()
    other = threading.Thread(target=bystander.wait, name="not-io", daemon=True)
    other.start()  # started before open: not a driver's thread, stays normal
    device = threading.Thread(target=bystander.wait, name="simulated-device", daemon=True)
    device.start()
    plc.add_realtime_threads([device])  # a simulator standing in for a device
    try:
        plc.run(0.03)
        status = plc.status()["realtime"]
        assert device.native_id is not None and other.native_id is not None
        if allowed:
            assert status["sched_fifo"] is True and status["priority"] == 3
            assert status["io_threads"] == ["simulated-device", "threaded-rx"]
            assert driver.policy_seen == os.SCHED_FIFO
            policy = os.sched_getscheduler(device.native_id) & ~os.SCHED_RESET_ON_FORK
            assert policy == os.SCHED_FIFO
        else:
            assert status["sched_fifo"] is False and status["io_threads"] == []
            assert driver.policy_seen == os.SCHED_OTHER
        assert os.sched_getscheduler(other.native_id) == os.SCHED_OTHER
    finally:
        plc.close()
        assert os.sched_getscheduler(device.native_id) == os.SCHED_OTHER
        bystander.set()
        other.join(5.0)
        device.join(5.0)
    assert os.sched_getscheduler(0) == os.SCHED_OTHER
    assert sys.getswitchinterval() == keep_switch_interval


def test_a_process_started_from_the_cycle_thread_runs_at_normal_priority(
        keep_switch_interval: float) -> None:
    """A load generator or helper forked from the real-time thread must not inherit
    SCHED_FIFO (a busy child would then starve the machine): SCHED_RESET_ON_FORK."""
    outcome: dict[str, object] = {}

    def cycle_thread() -> None:
        report = apply_realtime(RealtimeSettings(sched_fifo=True, priority=10), True)
        try:
            outcome["granted"] = report.sched_fifo
            if report.sched_fifo:
                outcome["parent"] = os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK
                pid = os.fork()
                if pid == 0:
                    os._exit(0 if os.sched_getscheduler(0) == os.SCHED_OTHER else 1)
                _, status = os.waitpid(pid, 0)
                outcome["child_normal"] = os.waitstatus_to_exitcode(status) == 0
        finally:
            release_realtime(report)

    worker = threading.Thread(target=cycle_thread)
    worker.start()
    worker.join()
    assert outcome["granted"] is _fifo_allowed()
    if outcome["granted"]:
        assert outcome["parent"] == os.SCHED_FIFO
        assert outcome["child_normal"] is True
