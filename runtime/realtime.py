"""Operating-system real-time settings for the cycle thread, where the OS allows them.

Each setting is tried and its outcome recorded, never raised: a PLC on a desktop or a
CI runner without privileges still runs, and ``plc check-cycle`` shows what was
granted.
"""

from __future__ import annotations

import gc
import os
from dataclasses import dataclass, field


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
    """

    sched_fifo: bool = False
    priority: int = 50
    lock_memory: bool = False
    gc_freeze: bool = True


@dataclass
class RealtimeReport:
    """What was granted; messages say why something was not."""

    sched_fifo: bool = False
    lock_memory: bool = False
    gc_frozen: bool = False
    messages: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, object]:
        """JSON-friendly form."""
        return {
            "sched_fifo": self.sched_fifo,
            "lock_memory": self.lock_memory,
            "gc_frozen": self.gc_frozen,
            "messages": list(self.messages),
        }


def apply_realtime(settings: RealtimeSettings) -> RealtimeReport:
    """Apply the settings to the calling thread and process."""
    report = RealtimeReport()
    if settings.sched_fifo:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(settings.priority))
            report.sched_fifo = True
        except (OSError, AttributeError) as err:
            report.messages.append(f"SCHED_FIFO not granted: {err}")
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
    if settings.gc_freeze:
        gc.collect()
        gc.freeze()
        gc.disable()
        report.gc_frozen = True
    return report


def collect_in_idle() -> None:
    """Run the youngest GC generation; called by the scheduler in idle time."""
    gc.collect(0)


def release_realtime(report: RealtimeReport) -> None:
    """Undo the GC changes at stop (scheduling and locks end with the thread)."""
    if report.gc_frozen:
        gc.enable()
        gc.unfreeze()
        report.gc_frozen = False
