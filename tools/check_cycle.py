"""``plc check-cycle``: real-time compliance of each task against its YAML budgets."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from io_config.builder import make_clock
from runtime.plc import Plc
from tools.project_loading import load
from tools.report import base_report

_CHECKS = (
    ("exec_p50_ms", "exec_ms", "p50", "exec p50"),
    ("exec_p99_ms", "exec_ms", "p99", "exec p99"),
    ("exec_max_ms", "exec_ms", "max", "exec max"),
    ("lateness_p99_ms", "lateness_ms", "p99", "lateness p99"),
    ("lateness_max_ms", "lateness_ms", "max", "lateness max"),
)


def evaluate(plc: Plc) -> tuple[list[str], bool]:
    """Table lines per task and whether every budget held."""
    ok = True
    lines: list[str] = []
    for task in plc.tasks:
        st = task.stats()
        budgets = task.config.budgets
        lines.append(f"task {task.name}: {st['cycles']} cycles of {st['interval_ms']:g} ms")
        lines.append(f"  {'figure':<14}{'measured':>11}{'budget':>10}  result")
        for key, group, stat, label in _CHECKS:
            limit = getattr(budgets, key)
            value = st[group].get(stat)
            verdict = "-"
            if limit is not None and value is not None:
                passed = value <= limit
                ok &= passed
                verdict = "ok" if passed else "MISS"
            lines.append(f"  {label:<14}{_fmt(value):>11}{_fmt(limit):>10}  {verdict}")
        verdict = "-"
        if budgets.overruns is not None:
            passed = task.overruns <= budgets.overruns
            ok &= passed
            verdict = "ok" if passed else "MISS"
        lines.append(f"  {'overruns':<14}{task.overruns:>11}"
                     f"{_fmt(budgets.overruns):>10}  {verdict}")
    return lines, ok


def check_cycle(config: str, overrides: list[str], cycles: int, report: str | None) -> int:
    """Run ``cycles`` cycles of the fastest task in real time; exit 1 on any miss."""
    from tools.machine import SimulatedMachine, running_plc

    project = load(config, overrides)
    clock = make_clock(project, virtual=False)
    machine = SimulatedMachine.from_project(project, None, clock)
    with running_plc(project, clock, machine) as plc:
        fastest = min(t.config.interval_s for t in plc.tasks)
        duration = cycles * fastest
        print(f"check-cycle: {cycles} cycles ({duration:g} s) in real time", file=sys.stderr)
        t0 = time.perf_counter()

        def progress(p: Plc) -> None:
            from tools.cli import progress_line

            task = p.tasks[0]
            progress_line(f"check-cycle: {task.cycles}/{cycles} cycles, exec p99 "
                          f"{task.exec_stats.percentile(99.0):.3f} ms, overruns {task.overruns}")

        plc.run(duration, progress, 1.0)
        if sys.stderr.isatty():
            sys.stderr.write("\n")
        wall = time.perf_counter() - t0
        lines, ok = evaluate(plc)
        for line in lines:
            print(line)
        rt = plc.realtime_report
        fifo = (f"on (priority {rt.priority}, {len(rt.io_threads)} I/O thread(s))"
                if rt.sched_fifo else "off")
        print(f"realtime: SCHED_FIFO {fifo}, switch interval {rt.switch_interval_ms:g} ms, "
              f"memory lock "
              f"{'on' if rt.lock_memory else 'off'}, gc frozen {'yes' if rt.gc_frozen else 'no'}"
              + ("".join(f"\n  note: {m}" for m in rt.messages)))
        print("result: PASS" if ok else "result: FAIL (a task missed a budget)")
        if report:
            data: dict[str, Any] = base_report(plc, plc.scheduler.deadline_s(plc.ticks), wall)
            data["check_cycle"] = {"pass": ok, "lines": lines}
            Path(report).write_text(json.dumps(data, indent=2) + "\n")
        return 0 if ok else 1


def _fmt(v: float | int | None) -> str:
    if v is None:
        return "-"
    return f"{v:.3f}" if isinstance(v, float) else str(v)
