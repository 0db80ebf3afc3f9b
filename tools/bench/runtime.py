"""Benchmark of the runtime itself: added cost per cycle and start lateness, next to a
bare sleep loop measured in the same run (issue: the runtime's overhead)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from io_config.builder import build_plc
from io_config.project import load_project
from runtime.clock import RealClock
from runtime.plc import Plc, PlcSettings
from runtime.process_image import ProcessImage
from runtime.stats import summarize
from runtime.task import Task, TaskConfig

DEMO = Path(__file__).resolve().parents[2] / "io_config" / "demo_standard_blocks.yaml"


def _bare_sleep_loop(cycles: int, interval_s: float, spin_s: float) -> list[float]:
    """Lateness (ms) of a plain loop sleeping to absolute deadlines, the baseline."""
    clock = RealClock(spin_s=spin_s)
    t0 = clock.now()
    late: list[float] = []
    for k in range(cycles):
        deadline = t0 + k * interval_s
        clock.sleep_until(deadline)
        late.append((clock.now() - deadline) * 1e3)
    return late


def _empty_plc(interval_s: float, spin_s: float) -> Plc:
    task = Task(TaskConfig("empty", interval_s, watchdog_s=1.0), [], [], lambda f: None)
    settings = PlcSettings(base_tick_s=interval_s)
    settings.realtime.gc_freeze = False
    return Plc(ProcessImage(), [task], [], settings, RealClock(spin_s=spin_s))


def run_runtime_bench(cycles: int = 300, interval_s: float = 0.010,
                      spin_s: float = 0.0002) -> dict[str, Any]:
    """Medians and p99 of the runtime's cost and lateness, with the bare-loop baseline.

    Returns
    -------
    dict
        ``bare_loop_lateness_ms``, ``empty_task`` (exec and lateness of a task with no
        block and no device), ``demo_task`` (the standard-blocks demo's 10 ms task) and
        ``added_cost_per_cycle_us`` (empty task exec p50, the scheduler's own work).
    """
    bare = _bare_sleep_loop(cycles, interval_s, spin_s)
    plc = _empty_plc(interval_s, spin_s)
    plc.run(cycles * interval_s)
    empty = plc.tasks[0]
    plc.close()
    project = load_project(DEMO)
    demo = build_plc(project, RealClock(spin_s=spin_s))
    demo.run(cycles * interval_s)
    main = demo.tasks[0]
    demo.close()
    # Added cost of one cycle of the scheduler loop, without sleeping: virtual clock.
    from runtime.clock import VirtualClock

    fast = _empty_plc(interval_s, spin_s)
    fast.clock = VirtualClock()
    n = 20000
    t0 = time.perf_counter()
    fast.run(n * interval_s)
    loop_us = (time.perf_counter() - t0) / n * 1e6
    fast.close()
    return {
        "cycles": cycles,
        "interval_ms": interval_s * 1e3,
        "bare_loop_lateness_ms": summarize(bare),
        "empty_task": {"exec_ms": empty.exec_stats.as_dict(),
                       "lateness_ms": empty.lateness_stats.as_dict()},
        "demo_task": {"exec_ms": main.exec_stats.as_dict(),
                      "lateness_ms": main.lateness_stats.as_dict(),
                      "blocks": len(main.calls)},
        "scheduler_loop_us_per_cycle": round(loop_us, 2),
    }
