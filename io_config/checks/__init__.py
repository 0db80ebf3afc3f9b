"""The semantic checks of a project, after the schema pass: one module per section.

:func:`run_checks` runs them in an order where each finds what it needs from the
ones before (blocks need tasks and variables; devices add variables, so addresses
are compared after them), passing a :class:`~io_config.checks.context.CheckContext`
along:

- :mod:`~io_config.checks.tasks`: names, intervals on the base tick
- :mod:`~io_config.checks.variables`: types, areas, addresses, values and ranges
- :mod:`~io_config.checks.devices`: drivers, their settings and declared variables
- :mod:`~io_config.checks.force_annotations`: ``force: allowed`` on a device's variables
- :mod:`~io_config.checks.addresses`: address sizes and overlaps across all variables
- :mod:`~io_config.checks.axes`: the PLCopen axes and the drives they move
- :mod:`~io_config.checks.st_sources`: the Structured Text files and their compilation
- :mod:`~io_config.checks.blocks`: block types and instances, with
  :mod:`~io_config.checks.block_params` and :mod:`~io_config.checks.block_wires`
- :mod:`~io_config.checks.task_blocks`: the block lists of the tasks
- :mod:`~io_config.checks.axis_blocks`: the motion blocks' axes, the axes' outputs
- :mod:`~io_config.checks.trace`: the ``trace`` section
- :mod:`~io_config.checks.retain`: the ``plc.retain`` section
"""

from __future__ import annotations

from io_config.checks.addresses import check_addresses
from io_config.checks.axes import check_axes
from io_config.checks.axis_blocks import check_axis_blocks
from io_config.checks.blocks import check_blocks
from io_config.checks.context import CheckContext
from io_config.checks.devices import check_devices
from io_config.checks.force_annotations import check_force_annotations
from io_config.checks.retain import check_retain
from io_config.checks.st_sources import check_st_sources
from io_config.checks.task_blocks import check_task_block_lists
from io_config.checks.tasks import check_tasks
from io_config.checks.trace import check_trace
from io_config.checks.variables import check_variables

__all__ = ["CheckContext", "run_checks"]


def run_checks(ctx: CheckContext) -> None:
    """Run every section check on ``ctx``, reporting into ``ctx.diag``.

    Parameters
    ----------
    ctx
        A context from :meth:`CheckContext.start`; filled with the checked tasks,
        variables, devices and blocks.
    """
    check_tasks(ctx)
    check_variables(ctx)
    check_devices(ctx)
    check_force_annotations(ctx)
    check_addresses(ctx)
    check_axes(ctx)
    check_blocks(ctx, check_st_sources(ctx))
    check_task_block_lists(ctx)
    check_axis_blocks(ctx)
    check_trace(ctx)
    check_retain(ctx)
