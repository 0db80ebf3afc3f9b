"""``plc check-cycle --plot``: per task, execution-time and lateness histograms with budgets.

The histograms are the tasks' own running histograms (log-spaced bins, see
:class:`runtime.stats.RunningStats`), summed over the repeated runs, so the picture
shows exactly the samples the verdicts were computed from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from runtime.stats import RunningStats
from tools.compliance.budgets import BudgetResult


@dataclass
class TaskHistograms:
    """Summed histogram counts of one task (the bin layout of ``RunningStats()``)."""

    exec_counts: list[int] = field(default_factory=list)
    lateness_counts: list[int] = field(default_factory=list)
    underflow: dict[str, int] = field(default_factory=dict)
    """Samples below the first bin (under 1 us), per group (``exec``, ``lateness``)."""

    def add(self, exec_stats: RunningStats, lateness_stats: RunningStats) -> None:
        """Add one run's samples."""
        for attr, st in (("exec_counts", exec_stats), ("lateness_counts", lateness_stats)):
            hist = st.histogram()
            counts = hist["counts"]
            under = hist["underflow"]
            assert isinstance(under, int)
            group = attr.split("_")[0]
            self.underflow[group] = self.underflow.get(group, 0) + under
            assert isinstance(counts, list)
            mine: list[int] = getattr(self, attr)
            if not mine:
                mine.extend(int(c) for c in counts)
            else:
                for i, c in enumerate(counts):
                    mine[i] += int(c)


_STYLE = {"p50": ":", "p99": "--", "max": "-"}


def plot_cycles(path: str, hists: Mapping[str, TaskHistograms],
                results: Sequence[BudgetResult], title: str) -> None:
    """Draw one row per task: exec-time histogram left, lateness histogram right.

    Budgets are vertical red lines (p50 dotted, p99 dashed, max solid), the measured
    figures grey lines of the same style.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    edges_obj = RunningStats().histogram()["edges_ms"]
    assert isinstance(edges_obj, list)
    edges = [float(e) for e in edges_obj]
    names = list(hists)
    fig, axes = plt.subplots(max(1, len(names)), 2, figsize=(12, 3.4 * max(1, len(names))),
                             squeeze=False)
    by_task: dict[str, dict[str, BudgetResult]] = {}
    for res in results:
        by_task.setdefault(res.task, {})[res.spec.key] = res
    for row, name in enumerate(names):
        h = hists[name]
        for col, (group, counts) in enumerate((("exec", h.exec_counts),
                                               ("lateness", h.lateness_counts))):
            ax = axes[row][col]
            _bars(ax, edges, counts)
            for stat, ls in _STYLE.items():
                r = by_task.get(name, {}).get(f"{group}_{stat}_ms")
                if r is None:
                    continue
                if r.measured is not None:
                    ax.axvline(float(r.measured), color="0.4", ls=ls, lw=1.0,
                               label=f"measured {stat} {float(r.measured):.3f} ms")
                if r.limit is not None:
                    ax.axvline(float(r.limit), color="red", ls=ls, lw=1.5,
                               label=f"budget {stat} {float(r.limit):g} ms")
            ax.set_xscale("log")
            ax.set_xlabel(f"{group} time [ms]" if group == "exec" else "start lateness [ms]")
            ax.set_ylabel("cycles")
            under = h.underflow.get(group, 0)
            n = sum(counts) + under
            ax.set_title(f"task {name}: {group} ({n} samples"
                         + (f", {under} under 1 us" if under else "") + ")"
                         + ("" if n else " - none on this clock"))
            ax.grid(True, alpha=0.3, which="both")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _bars(ax: object, edges: list[float], counts: list[int]) -> None:
    occupied = [i for i, c in enumerate(counts) if c]
    if not occupied:
        return
    lo, hi = occupied[0], occupied[-1] + 1
    left = edges[lo:hi]
    widths = [edges[i + 1] - edges[i] for i in range(lo, hi)]
    ax.bar(left, counts[lo:hi], width=widths, align="edge",  # type: ignore[attr-defined]
           color="tab:blue", alpha=0.7)
