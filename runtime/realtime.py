"""Operating-system real-time settings for the cycle thread, where the OS allows them.

Each setting is tried and its outcome recorded, never raised: a PLC on a desktop or a
CI runner without privileges still runs, and ``plc check-cycle``, the status and the
run report show what was granted.

On the real clock the cycle thread, and the drivers' I/O threads it waits on (those
started while the drivers opened), run under SCHED_FIFO by default when the OS grants
it (root or CAP_SYS_NICE); every other thread (the HMI's request thread, simulators,
the main thread's helpers) stays at normal priority. On the virtual clock there is no
deadline to meet, so nothing is changed and a run cannot starve the rest of the
machine.

The interpreter lock is handed over at most every ``sys.getswitchinterval()``: a cycle
thread woken while another Python thread runs waits up to that long. The default here
(:data:`SWITCH_INTERVAL_MS`) was chosen by measurement (``plc bench --only
isolation``, ``switch_interval``): a SCHED_FIFO periodic thread beside one busy Python
thread waited for the lock longer the longer the interval (lateness p50 over three
runs on the loaded 2-core development VM: 0.6-2.2 ms at 0.5 ms, 1.3-2.7 at 1 ms,
2.3-4.1 at 2 ms, 5.1-8.4 at 5 ms, and no better at 0.2 ms: 1.2-2.7), while the busy
thread's throughput did not change measurably; 0.5 ms is the shortest that helped.
"""

from __future__ import annotations

import contextlib
import gc
import os
import sys
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field

SWITCH_INTERVAL_MS = 0.5
"""Interpreter switch interval on the real clock (ms); Python's own default is 5 ms."""


@dataclass
class RealtimeSettings:
    """What the project asks for.

    Attributes
    ----------
    sched_fifo
        Run the cycle thread under SCHED_FIFO.
    priority
        SCHED_FIFO priority (1..99).
    lock_memory
        ``mlockall`` so the cycle never takes a page fault.
    gc_freeze
        Freeze the objects created at start-up and run collections in idle time
        instead of in the cycle.
    switch_interval_ms
        ``sys.setswitchinterval`` on the real clock (ms); 0 keeps Python's.
    """

    sched_fifo: bool = True
    priority: int = 50
    lock_memory: bool = False
    gc_freeze: bool = True
    switch_interval_ms: float = SWITCH_INTERVAL_MS


@dataclass
class RealtimeReport:
    """What was granted; messages say why something was not."""

    sched_fifo: bool = False
    priority: int = 0
    """SCHED_FIFO priority granted (0 when not granted)."""
    io_threads: list[str] = field(default_factory=list)
    """Drivers' I/O threads also put under SCHED_FIFO (their names)."""
    lock_memory: bool = False
    gc_frozen: bool = False
    switch_interval_ms: float = 0.0
    """The interpreter switch interval in force during the run (ms)."""
    messages: list[str] = field(default_factory=list)
    _thread_ids: list[int] = field(default_factory=list, repr=False)
    _previous_interval_s: float | None = field(default=None, repr=False)

    def as_dict(self) -> dict[str, object]:
        """JSON-friendly form."""
        return {
            "sched_fifo": self.sched_fifo,
            "priority": self.priority,
            "io_threads": list(self.io_threads),
            "lock_memory": self.lock_memory,
            "gc_frozen": self.gc_frozen,
            "switch_interval_ms": self.switch_interval_ms,
            "messages": list(self.messages),
        }


def apply_realtime(settings: RealtimeSettings, real_time: bool = True,
                   io_threads: Iterable[threading.Thread] = ()) -> RealtimeReport:
    """Apply the settings to the calling thread, ``io_threads`` and the process.

    Parameters
    ----------
    settings
        What the project asks for.
    real_time
        False on the virtual clock: scheduling and the switch interval stay as they are.
    io_threads
        The drivers' I/O threads the cycle waits on (scheduled like the cycle thread).
    """
    report = RealtimeReport()
    if settings.sched_fifo and not real_time:
        report.messages.append("SCHED_FIFO not used on the virtual clock")
    elif settings.sched_fifo:
        try:
            param = os.sched_param(settings.priority)
            # RESET_ON_FORK: a process started from the cycle thread (a load generator,
            # a helper) runs at normal priority, never as a real-time spinner.
            policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
            os.sched_setscheduler(0, policy, param)
            report.sched_fifo = True
            report.priority = settings.priority
            report._thread_ids.append(threading.get_native_id())
            for thread in io_threads:
                tid = thread.native_id
                if tid is None or not thread.is_alive():
                    continue
                try:
                    # On Linux a thread id names one thread of the process.
                    os.sched_setscheduler(tid, policy, param)
                except OSError as err:
                    report.messages.append(f"SCHED_FIFO not granted to {thread.name}: {err}")
                    continue
                report._thread_ids.append(tid)
                report.io_threads.append(thread.name)
        except (OSError, AttributeError) as err:
            report.messages.append(f"SCHED_FIFO not granted: {err}")
    if real_time and settings.switch_interval_ms > 0:
        report._previous_interval_s = sys.getswitchinterval()
        sys.setswitchinterval(settings.switch_interval_ms * 1e-3)
    report.switch_interval_ms = round(sys.getswitchinterval() * 1e3, 6)
    if settings.lock_memory:
        try:
            import ctypes

            libc = ctypes.CDLL("libc.so.6", use_errno=True)
            mcl_current, mcl_future = 1, 2
            if libc.mlockall(mcl_current | mcl_future) != 0:
                report.messages.append(
                    f"mlockall not granted: {os.strerror(ctypes.get_errno())}"
                )
            else:
                report.lock_memory = True
        except OSError as err:
            report.messages.append(f"mlockall not available: {err}")
    # Not on the virtual clock (no deadline to meet): a full collection costs 0.1-0.2 s
    # in a large process, which a caller that runs the PLC a cycle at a time (a test,
    # a co-simulation) would pay at every run.
    if settings.gc_freeze and real_time:
        gc.collect()
        gc.freeze()
        gc.disable()
        report.gc_frozen = True
    return report


def collect_in_idle() -> None:
    """Run the youngest GC generation; called by the scheduler in idle time."""
    gc.collect(0)


def release_realtime(report: RealtimeReport) -> None:
    """Undo the GC, switch-interval and scheduling changes at stop (idempotent).

    The threads keep running after the PLC (the main thread writes the report, stops
    the HMI and the simulators): they go back to normal scheduling.
    """
    if report.gc_frozen:
        gc.enable()
        gc.unfreeze()
        report.gc_frozen = False
    if report._previous_interval_s is not None:
        sys.setswitchinterval(report._previous_interval_s)
        report._previous_interval_s = None
    for tid in report._thread_ids:
        with contextlib.suppress(OSError):  # the thread has ended
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
    report._thread_ids.clear()
