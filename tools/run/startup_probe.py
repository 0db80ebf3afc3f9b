"""``plc run``'s start-up probe: is this machine fast enough for the project's cycles?

On the real clock the first :data:`PROBE_S` of a run are its probe: the tasks' warm-up
(``Task.warmup_cycles``) is stretched over it, so those cycles run as usual but are
kept out of the statistics and the watchdog, and their execution times are kept apart
(``Task.warmup_stats``). When a task's cycle then costs more than its watchdog for a
tenth of the probe's cycles, the machine cannot run the project: ``plc run`` says so
in one line, with the measured cost, and stops before a watchdog fault would.
"""

from __future__ import annotations

import math

from runtime.plc import Plc

PROBE_S = 0.5
"""Length of the start-up probe (s of PLC time)."""

SLOW_PERCENTILE = 90.0
"""A task is too slow when this percentile of its probe's execution times is above
its watchdog: a tenth of its cycles would overrun."""


def arm_probe(plc: Plc) -> None:
    """Stretch every task's warm-up over the probe (call before the first run)."""
    for task in plc.tasks:
        cycles = math.ceil(PROBE_S / task.config.interval_s)
        task.warmup_cycles = max(task.warmup_cycles, cycles)


class StartupProbe:
    """The probe of one run, as ``Plc.run``'s ``until``: True (end the run) once the
    probe found the machine too slow; the verdict is made once, when every task has
    finished its probe, and costs nothing after that.

    Parameters
    ----------
    plc
        The PLC about to run (its warm-ups are stretched here).
    """

    def __init__(self, plc: Plc) -> None:
        self.plc = plc
        arm_probe(plc)
        self.verdict: str | None = None
        """The too-slow line, once found."""
        self._decided = False

    def __call__(self) -> bool:
        if self._decided:
            return False
        if any(t.cycles < t.warmup_cycles for t in self.plc.tasks):
            return False
        self._decided = True
        self.verdict = too_slow(self.plc)
        return self.verdict is not None


def too_slow(plc: Plc) -> str | None:
    """The one line that says which task this machine is too slow for, or None.

    Only tasks that finished their probe are judged (a slow task with a long interval
    may not have run it yet).
    """
    for task in plc.tasks:
        stats = task.warmup_stats
        if stats.count < 10 or task.cycles < task.warmup_cycles:
            continue
        cost_ms = stats.percentile(SLOW_PERCENTILE)
        watchdog_ms = task.config.watchdog_s * 1e3
        if cost_ms > watchdog_ms:
            name = task.name
            return (f"this machine is too slow for task '{name}': its cycle costs "
                    f"{cost_ms:.1f} ms here (p{SLOW_PERCENTILE:g} of the first "
                    f"{stats.count} cycles; p50 {stats.percentile(50.0):.1f} ms), more "
                    f"than its {watchdog_ms:g} ms watchdog "
                    f"({task.config.interval_s * 1e3:g} ms interval); run it on a faster "
                    f"machine, raise tasks.{name}.interval_ms and tasks.{name}.watchdog_ms, "
                    f"or simulate it with --virtual-time")
    return None
