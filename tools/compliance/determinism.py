"""``plc check-determinism``: two virtual-clock runs with the same seed must agree.

On the virtual clock the PLC's time is the deadline of each cycle, the simulated
devices answer before the latch, and the twin's noise comes from the project's
``simulation.seed``; so two runs give the same values at the same cycles, and a
user's compliance test on the virtual clock never flakes. This command proves it
for a project: it runs it twice and compares the traces byte for byte and the
reports field by field, except the fields listed in :data:`EXCLUDED`, which are
measured on the host's wall clock (or assigned by its OS) by design.
"""

from __future__ import annotations

import difflib
import json
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tools.compliance.project_run import RunSpec, run_spec

EXCLUDED: tuple[tuple[tuple[str, ...], str], ...] = (
    (("wall_s",), "real time the run took"),
    (("speedup",), "PLC time over real time"),
    (("tasks", "*", "exec_ms"), "execution time, timed on the host's clock"),
    (("tasks", "*", "overruns"), "execution time over the watchdog: host timing"),
    (("tasks", "*", "watchdog_trips"), "execution time over the watchdog: host timing"),
    (("devices", "*", "stats", "last_exchange_ms"), "bus exchange time, host clock"),
    (("devices", "*", "endpoint"), "the simulator's OS-assigned port"),
    (("devices", "*", "drives", "*", "endpoint"), "the simulator's OS-assigned port"),
)
"""Report fields left out of the comparison, as key paths (``*``: any key), with why.

Faults with code ``watchdog`` are left out too (their message carries the
measured execution time; on the virtual clock they only warn, so they do not
change the run). Lateness and jitter stay in: on the virtual clock they are zero.
"""

WALL_CLOCK_FAULTS = ("watchdog",)
"""Fault codes raised from wall-clock measurements."""


@dataclass
class DeterminismResult:
    """Outcome of a determinism check."""

    runs: int
    cycles: int
    report_diff: list[str]
    trace_diff: list[str]
    trace_rows: int

    @property
    def ok(self) -> bool:
        """Reports (less the excluded fields) and traces identical."""
        return not self.report_diff and not self.trace_diff


def comparable(report: dict[str, Any]) -> dict[str, Any]:
    """``report`` without the :data:`EXCLUDED` fields and wall-clock faults (a copy)."""
    out: dict[str, Any] = json.loads(json.dumps(report, default=str))
    for path, _why in EXCLUDED:
        _drop(out, path)
    out["faults"] = [f for f in out.get("faults", []) if f.get("code") not in WALL_CLOCK_FAULTS]
    return out


def _drop(node: Any, path: tuple[str, ...]) -> None:
    if not isinstance(node, dict) or not path:
        return
    head, rest = path[0], path[1:]
    keys = list(node) if head == "*" else [head]
    for k in keys:
        if k not in node:
            continue
        if rest:
            _drop(node[k], rest)
        else:
            del node[k]


def check_determinism(config: str, overrides: Sequence[str], cycles: int,
                      scenario: str | None = None, runs: int = 2) -> DeterminismResult:
    """Run the project ``runs`` times on the virtual clock and compare.

    Parameters
    ----------
    config, overrides
        The project and ``--set`` overrides (e.g. ``simulation.seed=7``).
    cycles
        Cycles of the fastest task per run.
    scenario
        Simulation scenario; None takes the project's.
    runs
        Number of runs (at least 2); each is compared with the first.
    """
    if runs < 2:
        raise ValueError(f"expected at least 2 runs, found {runs}")
    reports: list[str] = []
    traces: list[list[str]] = []
    with tempfile.TemporaryDirectory(prefix="plc-determinism-") as tmp:
        for k in range(runs):
            trace = Path(tmp) / f"trace{k}.csv"
            outcome = run_spec(RunSpec(config, tuple(overrides), cycles, virtual=True,
                                       simulate=True, scenario=scenario, trace=str(trace)))
            reports.append(json.dumps(comparable(outcome.report), indent=1, sort_keys=True))
            traces.append(trace.read_text().splitlines() if trace.exists() else [])
    report_diff: list[str] = []
    trace_diff: list[str] = []
    for k in range(1, runs):
        report_diff += list(difflib.unified_diff(
            reports[0].splitlines(), reports[k].splitlines(), "run 1 report",
            f"run {k + 1} report", lineterm="", n=1))
        trace_diff += list(difflib.unified_diff(
            traces[0], traces[k], "run 1 trace", f"run {k + 1} trace", lineterm="", n=0))
    return DeterminismResult(runs, cycles, report_diff, trace_diff, len(traces[0]))


def check_determinism_command(config: str, overrides: Sequence[str], cycles: int,
                              scenario: str | None, runs: int) -> int:
    """``plc check-determinism``: print the verdict and the first differences."""
    res = check_determinism(config, overrides, cycles, scenario, runs)
    excluded = ", ".join(".".join(p) for p, _ in EXCLUDED)
    if res.ok:
        print(f"deterministic: {res.runs} virtual-clock runs of {res.cycles} cycles gave "
              f"identical reports and identical traces ({res.trace_rows} lines)")
        print(f"  (not compared, measured on the host: {excluded}; watchdog faults)")
        return 0
    print(f"NOT deterministic: {res.runs} virtual-clock runs of {res.cycles} cycles differ")
    for title, diff in (("report", res.report_diff), ("trace", res.trace_diff)):
        if diff:
            print(f"{title} differences (first 40 lines):")
            for line in diff[:40]:
                print(f"  {line}")
    return 1
