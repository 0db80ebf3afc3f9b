"""The measuring window the machine benchmarks share: the main job, warm-up, then counted.

``simulated_plc`` gives the project's PLC on the real clock with its simulated machine
started and attached (closed and stopped on leaving); ``measure_window`` runs it for a
warm-up and a counted window and returns the first task's figures over that window
only. Loads (a browser, WebSocket clients, an OPC UA subscriber, CPU hogs) are set up by
each benchmark between the two.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

from io_config.builder import make_clock
from io_config.project import Project
from runtime.plc import Plc
from tools.run.project_loading import load
from tools.simulation.machine import SimulatedMachine

KEYS = ("p50", "p99", "max")
"""Statistics each figure reports."""


def pick(stats: dict[str, Any]) -> dict[str, float]:
    """The p50, p99 and max of a RunningStats dict (ms, 3 decimals)."""
    return {k: round(float(stats[k]), 3) for k in KEYS}


def fault_counts(plc: Plc, first: int, end: int | None) -> dict[str, int]:
    """``"source code severity" -> count`` of ``plc.faults[first:end]``."""
    counts: dict[str, int] = {}
    for fault in plc.faults[first:end]:
        key = f"{fault.source} {fault.code} {fault.severity.name}"
        counts[key] = counts.get(key, 0) + 1
    return counts


@contextlib.contextmanager
def simulated_plc(config: str, overrides: list[str], scenario: str
                  ) -> Iterator[tuple[Project, Plc]]:
    """The project's PLC on the real clock with its simulated machine, not yet opened.

    Raises
    ------
    ValueError
        When the project has no simulation section.
    """
    project = load(config, overrides)
    machine = SimulatedMachine.from_project(project, scenario, make_clock(project, False))
    if machine is None:
        raise ValueError(f"{config} has no simulation section")
    with contextlib.ExitStack() as stack:
        machine.start()
        stack.callback(machine.stop)
        plc = machine.build_plc()
        stack.callback(plc.close)
        machine.attach(plc)
        yield project, plc


def measure_window(plc: Plc, warmup_s: float, duration_s: float,
                   at_start: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run warm-up + window (the PLC opened by the caller) and return the window's figures.

    Parameters
    ----------
    plc
        An opened PLC; it is started here.
    warmup_s, duration_s
        Warm-up and counted window (s of PLC time).
    at_start
        Called on the cycle thread when the window starts (a load's own counter).

    Returns
    -------
    dict
        ``cycles``, ``exec_ms`` and ``lateness_ms`` ({p50, p99, max}), ``overruns``,
        ``watchdog_trips``, ``plc_state``, ``faults`` and ``faults_in_warmup``
        (``"source code severity" -> count``) of the first task.
    """
    plc.command("start")
    task = plc.tasks[0]
    counted: dict[str, int] = {}

    def start_counting(p: Plc) -> None:
        # Called on the cycle thread between cycles, once the warm-up is over.
        if not counted:
            task.exec_stats.reset()
            task.lateness_stats.reset()
            counted.update(cycles=task.cycles, overruns=task.overruns,
                           watchdog_trips=task.watchdog_trips, faults=len(p.faults))
            if at_start is not None:
                at_start()

    plc.run(warmup_s + duration_s, start_counting, warmup_s)
    n = counted.get("faults", 0)
    return {
        "cycles": task.cycles - counted.get("cycles", 0),
        "exec_ms": pick(task.exec_stats.as_dict()),
        "lateness_ms": pick(task.lateness_stats.as_dict()),
        "overruns": task.overruns - counted.get("overruns", 0),
        "watchdog_trips": task.watchdog_trips - counted.get("watchdog_trips", 0),
        "plc_state": plc.state.value,
        "faults": fault_counts(plc, n, None),
        "faults_in_warmup": fault_counts(plc, 0, n),
    }
