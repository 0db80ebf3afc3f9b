"""Budget checks of a cycle-time compliance run: one result per task and budget.

A run's figures come from each task's ``stats()`` (the same dictionary the HMI and
the run report read). With several runs (``plc check-cycle --repeat K``) a budget
holds only when it holds in every run: the verdict is taken on the worst run, and
the spread (min, median, max over the runs) is reported beside it.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

TaskStats = Mapping[str, Any]
"""One task's ``Task.stats()`` dictionary."""


class Verdict(Enum):
    """Outcome of one budget check."""

    PASS = "pass"
    FAIL = "fail"
    UNCHECKED = "unchecked"
    """No budget set for this figure."""
    UNMEASURED = "unmeasured"
    """A budget is set but the run has no samples (lateness on the virtual clock)."""


@dataclass(frozen=True)
class BudgetSpec:
    """One budget key of the YAML ``budgets:`` block and where its figure comes from.

    Attributes
    ----------
    key
        Budget key (``exec_p99_ms``); also the figure's name in reports and JUnit.
    label
        Human label (``exec p99``).
    unit
        ``"ms"`` or ``""`` for counts.
    figure
        Reads the measured value from a task's stats; None when there are no samples.
    """

    key: str
    label: str
    unit: str
    figure: Callable[[TaskStats], float | int | None]


def _stat(group: str, name: str) -> Callable[[TaskStats], float | int | None]:
    def read(st: TaskStats) -> float | int | None:
        part = st.get(group) or {}
        if not part.get("count"):
            return None
        value = part.get(name)
        return None if value is None else float(value)

    return read


def _count(name: str) -> Callable[[TaskStats], float | int | None]:
    def read(st: TaskStats) -> float | int | None:
        if not st.get("exec_ms", {}).get("count"):
            return None
        return int(st.get(name, 0))

    return read


BUDGETS: tuple[BudgetSpec, ...] = (
    BudgetSpec("exec_p50_ms", "exec p50", "ms", _stat("exec_ms", "p50")),
    BudgetSpec("exec_p99_ms", "exec p99", "ms", _stat("exec_ms", "p99")),
    BudgetSpec("exec_max_ms", "exec max", "ms", _stat("exec_ms", "max")),
    BudgetSpec("lateness_p99_ms", "lateness p99", "ms", _stat("lateness_ms", "p99")),
    BudgetSpec("lateness_max_ms", "lateness max", "ms", _stat("lateness_ms", "max")),
    BudgetSpec("jitter_p99_ms", "jitter p99", "ms", _stat("jitter_ms", "p99")),
    BudgetSpec("overruns", "overruns", "", _count("overruns")),
    BudgetSpec("watchdog_trips", "watchdog trips", "", _count("watchdog_trips")),
)
"""Every budget, in report order."""


@dataclass(frozen=True)
class BudgetResult:
    """One task's figure against its budget, over one or more runs.

    Attributes
    ----------
    task
        Task name.
    spec
        Which budget.
    limit
        The budget (None: not set).
    values
        The figure of each run (None where a run had no samples).
    """

    task: str
    spec: BudgetSpec
    limit: float | int | None
    values: tuple[float | int | None, ...]

    @property
    def measured(self) -> float | int | None:
        """The worst (largest) value over the runs; None without samples."""
        vals = [v for v in self.values if v is not None]
        return max(vals) if vals else None

    @property
    def spread(self) -> tuple[float, float, float] | None:
        """(min, median, max) over the runs that measured the figure."""
        vals = [float(v) for v in self.values if v is not None]
        if not vals:
            return None
        return min(vals), float(statistics.median(vals)), max(vals)

    @property
    def verdict(self) -> Verdict:
        """PASS when the worst run is within the budget."""
        if self.limit is None:
            return Verdict.UNCHECKED
        m = self.measured
        if m is None:
            return Verdict.UNMEASURED
        return Verdict.PASS if m <= self.limit else Verdict.FAIL

    def message(self) -> str:
        """``exec p99 3.412 ms > budget 3.000 ms`` (with the runs when repeated)."""
        m, lim, unit = self.measured, self.limit, self.spec.unit
        u = f" {unit}" if unit else ""
        if lim is None:
            return f"{self.spec.label} {fmt(m)}{u} (no budget)"
        if m is None:
            return f"{self.spec.label}: no samples on this clock (budget {fmt(lim)}{u})"
        op = "<=" if m <= lim else ">"
        text = f"{self.spec.label} {fmt(m)}{u} {op} budget {fmt(lim)}{u}"
        if len(self.values) > 1:
            text += (f" (worst of {len(self.values)} runs: "
                     + ", ".join(fmt(v) for v in self.values) + ")")
        return text

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        sp = self.spread
        return {
            "task": self.task, "budget": self.spec.key, "label": self.spec.label,
            "unit": self.spec.unit, "limit": self.limit, "measured": self.measured,
            "values": list(self.values),
            "spread": None if sp is None else {"min": sp[0], "median": sp[1], "max": sp[2]},
            "verdict": self.verdict.value, "message": self.message(),
        }


def evaluate(runs: Sequence[Mapping[str, TaskStats]]) -> list[BudgetResult]:
    """Check every task's figures of every run against its budgets.

    Parameters
    ----------
    runs
        One ``{task name: Task.stats()}`` per run, all of the same project (the
        budgets are read from the first run's ``stats["budgets"]``).

    Returns
    -------
    list of BudgetResult
        Per task (in the first run's order), one per budget of :data:`BUDGETS`.
    """
    if not runs:
        return []
    out: list[BudgetResult] = []
    for task, first in runs[0].items():
        budgets = first.get("budgets") or {}
        for spec in BUDGETS:
            values = tuple(spec.figure(run[task]) for run in runs if task in run)
            out.append(BudgetResult(task, spec, budgets.get(spec.key), values))
    return out


def passed(results: Sequence[BudgetResult]) -> bool:
    """True when no budget failed (unmeasured and unchecked ones do not fail)."""
    return all(r.verdict is not Verdict.FAIL for r in results)


def table_lines(results: Sequence[BudgetResult], runs: int) -> list[str]:
    """The human table: per task, every figure, its budget and the verdict."""
    lines: list[str] = []
    task: str | None = None
    for r in results:
        if r.task != task:
            task = r.task
            head = f"  {'figure':<16}{'measured':>11}{'budget':>10}  result"
            if runs > 1:
                head += f"   spread over {runs} runs (min / median / max)"
            lines.append(f"task {task}:")
            lines.append(head)
        verdict = {Verdict.PASS: "ok", Verdict.FAIL: "MISS", Verdict.UNCHECKED: "-",
                   Verdict.UNMEASURED: "n/a"}[r.verdict]
        line = f"  {r.spec.label:<16}{fmt(r.measured):>11}{fmt(r.limit):>10}  {verdict:<6}"
        sp = r.spread
        if runs > 1 and sp is not None:
            f = fmt if r.spec.unit else (lambda v: f"{v:g}")
            line += f" {f(sp[0])} / {f(sp[1])} / {f(sp[2])}"
        lines.append(line.rstrip())
    return lines


def fmt(v: float | int | None) -> str:
    """A figure for a table: 3 decimals for ms, integers as they are, '-' for none."""
    if v is None:
        return "-"
    return str(v) if isinstance(v, int) and not isinstance(v, bool) else f"{v:.3f}"
