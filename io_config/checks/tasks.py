"""The ``tasks`` check: names, intervals on the base tick, the watchdog default."""

from __future__ import annotations

from typing import Any

from io_config.checks.context import CheckContext
from io_config.project_schema import PLC, TASK, default_of
from io_config.project_specs import TaskSpec


def check_tasks(ctx: CheckContext) -> None:
    """Check every task and add it to ``ctx.tasks``, in file order.

    A task's interval must be a whole multiple of ``plc.base_tick_ms``; its
    ``watchdog_ms`` defaults to the interval (set in the task's settings).

    Parameters
    ----------
    ctx
        The shared check state; ``ctx.tasks`` is filled.
    """
    base_ms = ctx.data.get("plc", {}).get("base_tick_ms", default_of(PLC, "base_tick_ms"))
    for name, t in ctx.data.get("tasks", {}).items():
        path = ("tasks", name)
        ctx.name_ok("task", name, path)
        interval = t.get("interval_ms", default_of(TASK, "interval_ms"))
        if not (_positive(interval) and _positive(base_ms)):
            ctx.tasks[name] = TaskSpec(name, t)
            continue  # the schema pass reported it
        ratio = interval / base_ms
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            ctx.diag.add((*path, "interval_ms"),
                         f"expected a multiple of the base tick {base_ms:g} ms, "
                         f"found {interval:g} ms")
        t.setdefault("watchdog_ms", interval)
        ctx.tasks[name] = TaskSpec(name, t)


def _positive(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0
