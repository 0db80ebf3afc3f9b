"""A finished project run seen by a test: report, figures, values, and assertions on them.

Returned by the ``plc_run`` fixture of :mod:`tools.pytest_plugin`. Every
``assert_*`` helper raises ``AssertionError`` with a message that says what was
expected, what was found and where (task, cycle, variable), so a CI log reads like
the ``plc check-cycle`` table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from runtime.faults import Severity
from runtime.plc import PlcState
from tools.compliance.budgets import BudgetResult, Verdict, evaluate
from tools.compliance.project_run import RunOutcome, RunSpec


class PlcResult:
    """The outcome of :func:`tools.compliance.project_run.run_spec`, with assertions.

    Parameters
    ----------
    spec
        What was run.
    outcome
        What the run left behind.
    """

    def __init__(self, spec: RunSpec, outcome: RunOutcome) -> None:
        self.spec = spec
        self.outcome = outcome

    # -- what a test reads --------------------------------------------------------

    @property
    def report(self) -> dict[str, Any]:
        """The run report (the keys of ``plc run --report``)."""
        return self.outcome.report

    @property
    def state(self) -> PlcState:
        """The PLC state at the end of the run."""
        return PlcState(self.report["plc_state"])

    @property
    def faults(self) -> list[dict[str, Any]]:
        """Faults raised during the run (``source, code, message, severity, cycle``)."""
        return list(self.report["faults"])

    def stats(self, task: str | None = None) -> dict[str, Any]:
        """A task's ``Task.stats()`` (the fastest task when ``task`` is None)."""
        return self.outcome.stats[self._task(task)]

    def value(self, name: str, cycle: int) -> Any:
        """A recorded variable's value after cycle ``cycle`` of the fastest task.

        Negative cycles count from the end (-1: the last cycle).

        Raises
        ------
        KeyError
            When ``name`` was not in ``record=``.
        IndexError
            When the run had no such cycle.
        """
        if name not in self.outcome.values:
            raise KeyError(f"{name!r} was not recorded; pass record=[{name!r}, ...] to "
                           f"plc_run (recorded: {sorted(self.outcome.values)})")
        series = self.outcome.values[name]
        if not -len(series) <= cycle < len(series):
            raise IndexError(f"{name}: no cycle {cycle} (the run had {len(series)} cycles)")
        return series[cycle]

    def values(self, name: str) -> list[Any]:
        """Every recorded value of ``name``, one per cycle of the fastest task."""
        self.value(name, 0)
        return list(self.outcome.values[name])

    def budget_results(self, task: str | None = None,
                       **budgets: float | int) -> list[BudgetResult]:
        """The budget checks of one task (every task when None and no ``budgets``).

        ``budgets`` (``exec_p99_ms=5.0``, ...) replace the YAML's for this check.
        """
        names = [self._task(task)] if task is not None or budgets else list(self.outcome.stats)
        runs: dict[str, dict[str, Any]] = {}
        for n in names:
            st = dict(self.outcome.stats[n])
            merged = dict(st.get("budgets") or {})
            unknown = set(budgets) - {k for k in merged} - _budget_keys()
            if unknown:
                raise KeyError(f"unknown budget(s) {sorted(unknown)}; expected some of "
                               f"{sorted(_budget_keys())}")
            merged.update(budgets)
            st["budgets"] = merged
            runs[n] = st
        return evaluate([runs])

    # -- assertions ---------------------------------------------------------------

    def assert_budgets(self, task: str | None = None, **budgets: float | int) -> None:
        """Every set budget holds (the YAML's, or those given here for ``task``).

        Budgets without samples on this clock (lateness and jitter on the virtual
        clock) are not checked; use the real clock and the ``plc_realtime`` marker.
        """
        failed = [r for r in self.budget_results(task, **budgets) if r.verdict is Verdict.FAIL]
        if failed:
            raise AssertionError("budget(s) missed: " + "; ".join(
                f"task {r.task}: {r.message()}" for r in failed))

    def assert_state(self, expected: PlcState | str) -> None:
        """The PLC ended in ``expected``: ``"run"``, ``"stop"``, ``"error"`` or the enum."""
        want = expected if isinstance(expected, PlcState) else PlcState(expected.upper())
        if self.state is not want:
            raise AssertionError(f"PLC state {self.state.value}, expected {want.value}; "
                                 f"faults: {self._fault_text(self.faults)}")

    def assert_no_faults(self, min_severity: Severity | str = Severity.WARNING) -> None:
        """No fault of ``min_severity`` or worse was raised."""
        level = _severity(min_severity)
        bad = [f for f in self.faults if Severity[f["severity"]] >= level]
        if bad:
            raise AssertionError(f"{len(bad)} fault(s) of severity {level.name} or worse: "
                                 + self._fault_text(bad))

    def assert_fault(self, code: str, source: str | None = None,
                     cycle: int | None = None) -> dict[str, Any]:
        """A fault with ``code`` (from ``source``, at ``cycle``) was raised; returns it."""
        for f in self.faults:
            if f["code"] == code and source in (None, f["source"]) and cycle in (
                    None, f["cycle"]):
                return f
        where = "".join([f" from {source}" if source else "",
                         f" at cycle {cycle}" if cycle is not None else ""])
        raise AssertionError(f"no fault {code!r}{where}; faults: {self._fault_text(self.faults)}")

    def assert_value(self, name: str, cycle: int, expected: Any, abs_tol: float = 0.0,
                     rel_tol: float = 0.0) -> None:
        """``name`` had ``expected`` after cycle ``cycle`` (numbers within the tolerances)."""
        got = self.value(name, cycle)
        if not _close(got, expected, abs_tol, rel_tol):
            tol = f" (abs {abs_tol:g}, rel {rel_tol:g})" if abs_tol or rel_tol else ""
            raise AssertionError(f"{name} after cycle {cycle}: {got!r}, expected "
                                 f"{expected!r}{tol}")

    # -- internals ----------------------------------------------------------------

    def _task(self, task: str | None) -> str:
        stats = self.outcome.stats
        if task is None:
            return min(stats, key=lambda n: stats[n]["interval_ms"])
        if task not in stats:
            raise KeyError(f"no task {task!r}; the project has {sorted(stats)}")
        return task

    @staticmethod
    def _fault_text(faults: Sequence[Mapping[str, Any]]) -> str:
        if not faults:
            return "none"
        shown = "; ".join(f"{f['source']}: {f['code']}: {f['message']} ({f['severity']}, "
                          f"cycle {f['cycle']})" for f in faults[:5])
        return shown + (f"; ... {len(faults) - 5} more" if len(faults) > 5 else "")


def _budget_keys() -> set[str]:
    from tools.compliance.budgets import BUDGETS

    return {b.key for b in BUDGETS}


def _severity(s: Severity | str) -> Severity:
    if isinstance(s, Severity):
        return s
    try:
        return Severity[s.upper()]
    except KeyError:
        raise ValueError(f"expected a severity {[v.name for v in Severity]}, found {s!r}"
                         ) from None


def _close(got: Any, expected: Any, abs_tol: float, rel_tol: float) -> bool:
    if isinstance(expected, list | tuple):
        return (isinstance(got, list | tuple) and len(got) == len(expected)
                and all(_close(g, e, abs_tol, rel_tol) for g, e in zip(got, expected,
                                                                        strict=True)))
    if isinstance(expected, bool) or isinstance(got, bool):
        return bool(got == expected)
    if isinstance(expected, int | float) and isinstance(got, int | float):
        return math.isclose(float(got), float(expected), abs_tol=abs_tol, rel_tol=rel_tol)
    return bool(got == expected)
