"""Which tasks are due when: several tasks on one base tick, absolute deadlines.

Deadlines are ``start + k * base_tick`` computed from the integer tick count, so a
long run never drifts. When the real clock falls behind by more than a tick, the
missed deadlines of a task are skipped (and counted), not run in a burst.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import gcd

from runtime.errors import ConfigError
from runtime.task import Task


def ticks_per_cycle(interval_s: float, base_tick_s: float) -> int:
    """Interval as a whole number of base ticks.

    Raises
    ------
    ConfigError
        When the interval is not a positive multiple of the base tick.
    """
    ratio = interval_s / base_tick_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ConfigError(
            [f"task interval {interval_s * 1e3:g} ms is not a multiple of the base tick "
             f"{base_tick_s * 1e3:g} ms"]
        )
    return n


class Scheduler:
    """Tick arithmetic for a set of tasks.

    Parameters
    ----------
    tasks
        The tasks; run in priority order (lower number first) when due together.
    base_tick_s
        Base tick (s); every task interval is a multiple of it.
    """

    def __init__(self, tasks: Sequence[Task], base_tick_s: float) -> None:
        self.base_tick_s = base_tick_s
        self.tasks = sorted(tasks, key=lambda t: t.config.priority)
        self.periods = [ticks_per_cycle(t.config.interval_s, base_tick_s) for t in self.tasks]
        self._hyper = 1
        for p in self.periods:
            self._hyper = self._hyper * p // gcd(self._hyper, p)

    def due(self, tick: int) -> list[Task]:
        """Tasks whose cycle starts on ``tick``, in priority order."""
        return [t for t, p in zip(self.tasks, self.periods, strict=True) if tick % p == 0]

    def next_tick(self, tick: int) -> int:
        """The first tick after ``tick`` on which any task is due."""
        return min((tick // p + 1) * p for p in self.periods) if self.periods else tick + 1

    def deadline_s(self, tick: int) -> float:
        """Clock time (s) of a tick, relative to the run's start."""
        return tick * self.base_tick_s

    def skip_to(self, planned: int, now_tick: float) -> int:
        """The planned tick, or, when the clock is already past it, the next due tick
        in the future; the cycles of each task in between are counted as skipped.

        Parameters
        ----------
        planned
            The tick planned next.
        now_tick
            The present time in ticks (fractional).
        """
        if now_tick <= planned:
            return planned
        nxt = planned
        while nxt < now_tick:
            for t in self.due(nxt):
                t.skipped += 1
                t.overruns += 1
            nxt = self.next_tick(nxt)
        return nxt
