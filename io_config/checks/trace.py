"""The ``trace`` check: traced variables exist, the task exists, the file can be created."""

from __future__ import annotations

import os
from pathlib import Path

from io_config.checks.context import CheckContext


def check_trace(ctx: CheckContext) -> None:
    """Report unknown traced variables, an unknown task and an unwritable file folder.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.variables`` and ``ctx.tasks``.
    """
    trace = ctx.data.get("trace")
    if not trace:
        return
    for i, name in enumerate(trace.get("variables", [])):
        if name not in ctx.variables:
            ctx.known_variable(name, ("trace", "variables", i))
    if "task" in trace:
        ctx.task_of(("trace",), trace["task"])
    target = trace.get("path")
    if isinstance(target, str) and target:
        # The run creates the file (relative to the working folder); a missing or
        # read-only folder would stop it at start.
        folder = Path(target).parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            ctx.diag.add(("trace", "path"), f"expected a file in an existing, writable "
                                            f"folder, found {target!r}")
