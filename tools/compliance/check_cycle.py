"""``plc check-cycle``: real-time compliance of each task against its YAML budgets.

One check is ``repeat`` runs of ``warmup + cycles`` cycles of the fastest task on
the real clock, each with a fresh PLC and simulated devices. Cycles are executed
cycles: a deadline skipped because the PLC was too late for it is counted in
``skipped``, not as a cycle. The first ``warmup`` cycles of every task are run but
not counted (start-up: first Modbus connection, caches, the drives' state machine).
A budget holds when it holds in every run; the table, the JSON report and the JUnit
XML give the worst run and the spread.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.builder import make_clock
from runtime.plc import Plc
from runtime.task import Task
from tools.compliance.background_load import (
    LoadKind,
    LoadRecord,
    LoadSpec,
    MachineLoad,
    hmi_load,
    parse_loads,
)
from tools.compliance.budgets import BudgetResult, evaluate, passed, table_lines
from tools.compliance.cycle_plot import TaskHistograms
from tools.run.project_loading import load
from tools.run.report import base_report


@dataclass
class CheckCycleOptions:
    """What ``plc check-cycle`` was asked for."""

    config: str
    overrides: list[str] = field(default_factory=list)
    cycles: int = 1000
    warmup: int = 0
    repeat: int = 1
    report: str | None = None
    junit: str | None = None
    plot: str | None = None
    quiet: bool = False
    loads: list[str] = field(default_factory=list)
    """``--load`` options: ``cpu:N``, ``io``, ``hmi``."""


@dataclass
class RunResult:
    """One run's figures."""

    stats: dict[str, dict[str, Any]]
    report: dict[str, Any]
    realtime: dict[str, Any]


@dataclass
class CheckResult:
    """The whole check: every run and the verdicts."""

    runs: list[RunResult]
    results: list[BudgetResult]
    histograms: dict[str, TaskHistograms]
    wall_s: float
    project_name: str
    load: LoadRecord
    loadavg_before: tuple[float, float, float]

    @property
    def state_failures(self) -> list[str]:
        """Why a run did not end in RUN (its first ERROR fault), one line per run."""
        out: list[str] = []
        for k, run in enumerate(self.runs):
            state = run.report["plc_state"]
            if state != "RUN":
                errors = [f for f in run.report["faults"] if f["severity"] == "ERROR"]
                why = (f"; first error: {errors[0]['source']}: {errors[0]['code']}: "
                       f"{errors[0]['message']} (cycle {errors[0]['cycle']})" if errors else "")
                out.append(f"run {k + 1}: the PLC ended in {state}, not RUN{why}")
        return out

    @property
    def ok(self) -> bool:
        """No budget failed in any run and every run ended in RUN.

        A PLC that left RUN stopped calling its blocks, so its figures no longer
        describe the program: the check fails.
        """
        return passed(self.results) and not self.state_failures


def _install_warmup(task: Task, warmup: int) -> None:
    """Forget the task's statistics when its first ``warmup`` cycles are done.

    A cycle observer runs after the cycle's publish and before its figures are
    added, so resetting while the task is on cycle number ``warmup`` (0-based)
    counts that cycle and every later one.
    """
    if warmup <= 0:
        return

    def observe(t: Task, now_s: float) -> None:
        if t.cycles == warmup:
            t.reset_stats()

    task.cycle_observers.append(observe)


MAX_STRETCH = 10.0
"""A run ends after this many times its nominal duration even if short of cycles."""


def _stop_after(plc: Plc, task: Task, cycles: int) -> None:
    """Stop the run after ``task``'s cycle number ``cycles`` (deadlines skipped because
    the PLC was too late for them are not cycles: the count stays exact)."""

    def observe(t: Task, now_s: float) -> None:
        if t.cycles + 1 >= cycles:
            plc.request_stop()

    task.cycle_observers.append(observe)


def _start_after_first_cycle(task: Task, load: MachineLoad) -> None:
    """Start the cpu/io load once the PLC has opened its devices and run one cycle.

    The devices' opening (first Modbus read, the drives' state machine) runs on the
    quiet machine: a check of cycle times, not of start-up. Starting the processes
    delays the next cycles by a few milliseconds; ``--warmup`` leaves them out.
    """
    if not load.specs:
        return

    def observe(t: Task, now_s: float) -> None:
        if t.cycles == 0:
            load.start()

    task.cycle_observers.append(observe)


def run_once(opts: CheckCycleOptions, index: int, loads: list[LoadSpec] | None = None,
             record: LoadRecord | None = None) -> tuple[RunResult, dict[str, Task]]:
    """One run on the real clock with the project's simulated devices (if any).

    With an ``hmi`` load the project's HMI is served and open in headless Chromium
    during the run (the cpu and io loads are the caller's, see :func:`run_check`).
    """
    from tools.simulation.project_simulation import running_plc, simulation_of

    project = load(opts.config, list(opts.overrides))
    clock = make_clock(project, virtual=False)
    with running_plc(project, clock, simulation_of(project, clock)) as plc:
        fastest = min(t.config.interval_s for t in plc.tasks)
        duration = (opts.cycles + opts.warmup) * fastest
        _stop_after(plc, min(plc.tasks, key=lambda t: t.config.interval_s),
                    opts.cycles + opts.warmup)
        for task in plc.tasks:
            # Slower tasks warm up over the same stretch of time as the fastest.
            ratio = max(1, round(task.config.interval_s / fastest))
            _install_warmup(task, opts.warmup // ratio)
        if not opts.quiet:
            print(f"check-cycle: run {index + 1}/{opts.repeat}: {opts.cycles} cycles "
                  f"(+{opts.warmup} warm-up, {duration:g} s) in real time", file=sys.stderr)
        rec = record or LoadRecord()
        background = MachineLoad(loads or [], rec)
        _start_after_first_cycle(plc.tasks[0], background)
        with contextlib.ExitStack() as stack:
            stack.callback(background.stop)
            if any(s.kind is LoadKind.HMI for s in loads or ()):
                stack.enter_context(hmi_load(plc, project, rec))
            t0 = time.perf_counter()
            # The bound only ends a run that cannot keep up at all; normally the
            # fastest task's last counted cycle stops it.
            plc.run(duration * MAX_STRETCH,
                    None if opts.quiet else _progress(opts.cycles + opts.warmup), 1.0)
        if sys.stderr.isatty() and not opts.quiet:
            sys.stderr.write("\n")
        wall = time.perf_counter() - t0
        stats = {t.name: t.stats() for t in plc.tasks}
        report = base_report(plc, plc.scheduler.deadline_s(plc.ticks), wall)
        for name, st in stats.items():
            report["tasks"][name]["jitter_ms"] = {k: st["jitter_ms"].get(k)
                                                  for k in ("p50", "p99", "max")}
            report["tasks"][name]["counted_cycles"] = st["exec_ms"]["count"]
        return (RunResult(stats, report, plc.realtime_report.as_dict()),
                {t.name: t for t in plc.tasks})


def run_check(opts: CheckCycleOptions) -> CheckResult:
    """Run the check (every repeat) and evaluate the budgets."""
    if opts.cycles < 1 or opts.warmup < 0 or opts.repeat < 1:
        from runtime.errors import ConfigError

        raise ConfigError([f"--cycles:1:1: check-cycle: expected --cycles >= 1, --warmup "
                           f">= 0 and --repeat >= 1, found {opts.cycles}, {opts.warmup}, "
                           f"{opts.repeat}"])
    specs = parse_loads(opts.loads)
    record = LoadRecord()
    loadavg = os.getloadavg()
    t0 = time.perf_counter()
    runs: list[RunResult] = []
    hists: dict[str, TaskHistograms] = {}
    name = Path(opts.config).stem
    record.specs = list(specs)
    for k in range(opts.repeat):
        run, tasks = run_once(opts, k, specs, record)
        runs.append(run)
        for tname, task in tasks.items():
            hists.setdefault(tname, TaskHistograms()).add(task.exec_stats, task.lateness_stats)
    results = evaluate([r.stats for r in runs])
    return CheckResult(runs, results, hists, time.perf_counter() - t0, name, record, loadavg)


def conditions(opts: CheckCycleOptions, check: CheckResult) -> dict[str, str]:
    """What the run was made under, as JUnit properties."""
    rt = check.runs[-1].realtime
    return {
        "config": opts.config,
        "overrides": " ".join(opts.overrides),
        "cycles": str(opts.cycles),
        "warmup_cycles": str(opts.warmup),
        "repeat": str(opts.repeat),
        "clock": "real",
        "load": check.load.describe(),
        "load_notes": "; ".join(check.load.notes),
        "cpus": str(os.cpu_count()),
        "loadavg_before": " ".join(f"{v:.2f}" for v in check.loadavg_before),
        "sched_fifo": str(rt["sched_fifo"]).lower(),
        "lock_memory": str(rt["lock_memory"]).lower(),
        "gc_frozen": str(rt["gc_frozen"]).lower(),
        "realtime_notes": "; ".join(rt["messages"]),
    }


def check_cycle(opts: CheckCycleOptions) -> int:
    """Run the check, print the table, write the outputs asked for; exit 1 on a miss."""
    check = run_check(opts)
    lines = table_lines(check.results, opts.repeat)
    for line in lines:
        print(line)
    rt = check.runs[-1].realtime
    print(f"load: {check.load.describe()}" + "".join(f"\n  {n}" for n in check.load.notes)
          + f"\nmachine: {os.cpu_count()} CPU(s), load average before the run "
          + " / ".join(f"{v:.2f}" for v in check.loadavg_before) + " (1/5/15 min)")
    fifo = (f"on (priority {rt['priority']}, {len(rt['io_threads'])} I/O thread(s))"
            if rt["sched_fifo"] else "off")
    print(f"realtime: SCHED_FIFO {fifo}, switch interval {rt['switch_interval_ms']:g} ms, "
          f"memory lock {'on' if rt['lock_memory'] else 'off'}, gc frozen "
          f"{'yes' if rt['gc_frozen'] else 'no'}"
          + "".join(f"\n  note: {m}" for m in rt["messages"]))
    states = check.state_failures
    for line in states:
        print(f"plc state: {line}")
    if not states:
        print(f"plc state: RUN at the end of every run ({opts.repeat})")
    print("result: PASS" if check.ok else "result: FAIL ("
          + ", ".join(w for w, bad in (("a task missed a budget", not passed(check.results)),
                                       ("the PLC left RUN", bool(states))) if bad) + ")")
    if opts.report:
        data: dict[str, Any] = dict(check.runs[-1].report)
        data["check_cycle"] = {
            "pass": check.ok, "state_failures": states, "cycles": opts.cycles,
            "warmup_cycles": opts.warmup,
            "repeat": opts.repeat, "conditions": conditions(opts, check),
            "load": check.load.as_dict(),
            "results": [r.as_dict() for r in check.results], "lines": lines,
            "runs": [r.report for r in check.runs],
        }
        Path(opts.report).write_text(json.dumps(data, indent=2) + "\n")
        print(f"report: {opts.report}")
    if opts.junit:
        from tools.compliance.junit_report import write_junit

        write_junit(opts.junit, check.results, check.project_name, check.wall_s,
                    conditions(opts, check), states)
        print(f"junit: {opts.junit}")
    if opts.plot:
        from tools.compliance.cycle_plot import plot_cycles

        title = (f"{opts.config}: {opts.cycles} cycles x {opts.repeat} run(s), "
                 f"{opts.warmup} warm-up excluded, load {check.load.describe()}, "
                 f"SCHED_FIFO {'on' if rt['sched_fifo'] else 'off'}")
        plot_cycles(opts.plot, check.histograms, check.results, title)
        print(f"plot: {opts.plot}")
    return 0 if check.ok else 1


def _progress(total: int) -> Any:
    def show(p: Plc) -> None:
        from tools.commands.console import progress_line

        task = p.tasks[0]
        progress_line(f"check-cycle: {task.cycles}/{total} cycles, exec p99 "
                      f"{task.exec_stats.percentile(99.0):.3f} ms, overruns {task.overruns}")

    return show
