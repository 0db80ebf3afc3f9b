"""The motion blocks against the axes: each names an axis of its task, and nothing
else writes what an axis writes.

A block of a motion type (``MC_Power``, ``MC_MoveAbsolute``, ...) names its axis in
the ``Axis`` parameter; the axis must exist and be cycled in the block's task (that
of its drive's device). An axis owns its drive's ``enable``, ``target_position`` and
``fault_reset``: a block output wired to one of them is an error.
"""

from __future__ import annotations

from function_blocks.motion.axis_block import AxisBlock
from io_config.checks.context import CheckContext
from runtime.drivers.cia402.roles import DriveRole, drive_variable_name

AXIS_WRITES = (DriveRole.ENABLE, DriveRole.TARGET_POSITION, DriveRole.FAULT_RESET)
"""The drive variables an axis writes each cycle."""


def check_axis_blocks(ctx: CheckContext) -> None:
    """Report motion blocks naming no axis of their task, and writes to axis outputs.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.blocks`` and ``ctx.axes``.
    """
    owned = {drive_variable_name(a.device, a.drive, role): a
             for a in ctx.axes.values() for role in AXIS_WRITES}
    for name, spec in ctx.blocks.items():
        for port, wire in spec.outputs.items():
            for variable in wire.names:
                axis = owned.get(variable)
                if axis is not None:
                    loc = ctx.diag.locate(axis.path)
                    ctx.diag.add((*spec.path, "outputs", port),
                                 f"{variable!r} is written by axis {axis.name!r} (axes."
                                 f"{axis.name} at {loc.file}:{loc.line}); one writer per "
                                 "variable")
        if not issubclass(spec.cls, AxisBlock) or "Axis" not in spec.params:
            continue
        axis_name = spec.params["Axis"]
        found = ctx.axes.get(axis_name)
        declared = ctx.data.get("axes", {})
        if found is None and axis_name not in declared:
            known = ", ".join(sorted(declared)) or "none declared"
            ctx.diag.add((*spec.path, "params", "Axis"),
                         f"expected an axis of the axes: section ({known}), found "
                         f"{axis_name!r}")
        elif found is None:
            continue  # the axis has errors of its own, reported by the axes check
        elif found.task != spec.task:
            ctx.diag.add((*spec.path, "task"),
                         f"block {name!r} runs in task {spec.task!r} but axis {axis_name!r} "
                         f"is cycled in task {found.task!r} (that of device {found.device!r})")
