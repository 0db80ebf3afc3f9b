"""Run a project for a number of cycles and keep what a test wants to look at.

The engine behind the pytest plugin (:mod:`tools.pytest_plugin`) and
``plc check-determinism``: load the project (with ``--set`` overrides), start its
simulated devices when asked (:mod:`tools.simulation.project_simulation`), run N cycles of the
fastest task on the virtual or the real clock, and return the run report, the
per-task statistics and the values of chosen variables after each cycle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from io_config.builder import attach_trace, make_clock
from runtime.errors import ConfigError
from runtime.task import Task
from tools.run.project_loading import load
from tools.run.report import base_report


@dataclass
class RunSpec:
    """What to run.

    Attributes
    ----------
    config
        Project YAML file.
    overrides
        ``KEY.PATH=VALUE`` as for ``--set`` (e.g. ``devices.adc.host=192.168.0.20``
        to reach a real device instead of the simulated one).
    cycles
        Cycles of the fastest task to run.
    virtual
        Virtual clock (as fast as the work allows, reproducible) or the real clock.
    simulate
        Start the project's simulated devices (its ``simulation:`` or
        ``device_simulation:`` section); False runs against the devices the YAML (and
        ``overrides``) name.
    scenario
        Simulation scenario; None takes the project's.
    record
        Variables whose value is kept after every cycle of the fastest task.
    trace
        Write the project's trace (all variables without a ``trace:`` section) here.
    """

    config: str
    overrides: Sequence[str] = ()
    cycles: int = 100
    virtual: bool = True
    simulate: bool = True
    scenario: str | None = None
    record: Sequence[str] = ()
    trace: str | None = None


@dataclass
class RunOutcome:
    """What a run left behind.

    Attributes
    ----------
    report
        The run report (the keys of ``plc run --report``, plus what the simulation
        reports: the accuracy figures of the capsule machine, the plant's of
        ``device_simulation``).
    stats
        Each task's ``Task.stats()`` at the end (figures, budgets, counters).
    values
        Per recorded variable, its value after each cycle of the fastest task
        (index = cycle number, from 0).
    """

    report: dict[str, Any]
    stats: dict[str, dict[str, Any]]
    values: dict[str, list[Any]] = field(default_factory=dict)


def run_spec(spec: RunSpec) -> RunOutcome:
    """Run ``spec`` and return its outcome (the PLC and simulators closed).

    Raises
    ------
    runtime.errors.ConfigError
        For a project error, an unknown recorded variable or ``cycles < 1``.
    """
    import time

    from tools.simulation.project_simulation import running_plc, simulation_of

    if spec.cycles < 1:
        raise ConfigError([f"{spec.config}:1:1: cycles: expected at least 1, found "
                           f"{spec.cycles}"])
    project = load(spec.config, list(spec.overrides))
    clock = make_clock(project, spec.virtual)
    simulation = simulation_of(project, clock, spec.scenario) if spec.simulate else None
    with running_plc(project, clock, simulation) as plc:
        missing = [n for n in spec.record if n not in plc.image]
        if missing:
            raise ConfigError([f"{spec.config}:1:1: record: no variable {n!r} in the "
                               "project" for n in missing])
        fastest = min(plc.tasks, key=lambda t: t.config.interval_s)
        values: dict[str, list[Any]] = {n: [] for n in spec.record}
        if spec.record:
            variables = [(n, plc.image[n]) for n in spec.record]

            def keep(task: Task, now_s: float) -> None:
                for name, var in variables:
                    values[name].append(_plain(var.value))

            fastest.cycle_observers.append(keep)
        if spec.trace:
            attach_trace(plc, project, spec.trace)
        t0 = time.perf_counter()
        plc.run(spec.cycles * fastest.config.interval_s)
        wall = time.perf_counter() - t0
        report = base_report(plc, plc.scheduler.deadline_s(plc.ticks), wall)
        if simulation is not None:
            report.update(simulation.report())
        stats = {t.name: t.stats() for t in plc.tasks}
    return RunOutcome(report, stats, values)


def _plain(value: Any) -> Any:
    """A copy a later cycle cannot change (arrays as nested lists)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
