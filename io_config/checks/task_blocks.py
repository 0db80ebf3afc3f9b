"""The blocks of each task: the ``tasks.NAME.blocks`` lists against the blocks' ``task``.

A task that lists its blocks runs them in that order; blocks it does not list follow
in file order. A listed block belongs to the listing task whatever its own ``task``
default said, and a ``task`` it gives explicitly must agree.
"""

from __future__ import annotations

from io_config.checks.context import CheckContext


def check_task_block_lists(ctx: CheckContext) -> None:
    """Check the block lists of the tasks; set each block's task and each task's blocks.

    Parameters
    ----------
    ctx
        The shared check state; updates ``BlockSpec.task`` in ``ctx.blocks`` and
        ``TaskSpec.blocks`` in ``ctx.tasks``.
    """
    listed: dict[str, str] = {}
    for tname, task in ctx.tasks.items():
        order = task.settings.get("blocks")
        path = ("tasks", tname, "blocks")
        if order is None:
            continue
        for i, bname in enumerate(order):
            if bname not in ctx.data.get("blocks", {}):
                ctx.diag.add((*path, i), f"unknown block {bname!r}")
            elif bname in listed:
                ctx.diag.add((*path, i), f"block {bname!r} is already listed in task "
                                         f"{listed[bname]!r}")
            else:
                listed[bname] = tname
    for bname, block in ctx.blocks.items():
        owner = listed.get(bname)
        if owner is not None:
            if "task" in ctx.data["blocks"][bname] and block.task != owner:
                ctx.diag.add((*block.path, "task"),
                             f"block is listed in task {owner!r}, found task {block.task!r}")
            block.task = owner
    for tname, task in ctx.tasks.items():
        order = task.settings.get("blocks")
        if order is not None:
            task.blocks = [b for b in order if b in ctx.blocks]
        task.blocks += [b for b, spec in ctx.blocks.items()
                        if spec.task == tname and b not in task.blocks
                        and b not in listed]
