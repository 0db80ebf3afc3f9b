"""How long a cycle waits for simulated devices on the real clock.

A real drive or I/O module has a processor of its own and answers a SYNC or a request
within a millisecond, whatever the PLC's host is doing. A simulator shares that host
(in-process ones also the interpreter lock) and, on a slow or busy machine, may not
have run yet when the next cycle latches: its lateness is the host's, not a device
fault. So on the real clock each task of a simulated machine waits, before its latch,
at most :data:`ANSWER_WAIT_SHARE` of its interval for the answers its simulated devices
owe (``Task.answer_wait_s``; real devices never get this wait). The wait is not the
PLC's execution time; the task's statistics show it (``answer_wait_ms``), and a device
that stays silent is still found by its driver's supervision after the wait.
"""

from __future__ import annotations

from runtime.plc import Plc

ANSWER_WAIT_SHARE = 0.4
"""Share of a task's interval a cycle may wait for simulated devices' answers: with
the capsule cycle's 2-4 ms of work it keeps the cycle within its interval."""


def wait_for_simulated_answers(plc: Plc) -> None:
    """Give every task of ``plc`` its bounded wait for simulated devices (real clock only;
    the virtual clock waits for them anyway)."""
    if plc.clock.is_virtual:
        return
    for task in plc.tasks:
        task.answer_wait_s = ANSWER_WAIT_SHARE * task.config.interval_s
