"""The ``blocks`` check: type, task, parameters and wiring of every block instance.

Parameters are checked in :mod:`io_config.checks.block_params`, each port's wiring in
:mod:`io_config.checks.block_wires`; here a block is put together, its outputs are
checked for one writer per variable, and it is created once to let it refuse its
parameters and shapes.
"""

from __future__ import annotations

from io_config.block_types import resolve_block_type
from io_config.checks.block_params import check_params
from io_config.checks.block_wires import check_wires
from io_config.checks.context import CheckContext
from io_config.checks.st_sources import StSources
from io_config.project_specs import BlockSpec, Wire
from io_config.structured_text.errors import StCompileError
from runtime.address import Area
from runtime.errors import PlcError
from runtime.schema_walk import KeyPath


def check_blocks(ctx: CheckContext, st: StSources) -> None:
    """Check every block instance and add it to ``ctx.blocks``.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.tasks`` and ``ctx.variables``, fills
        ``ctx.blocks``.
    st
        What the ``st_sources`` check found: the files block types may come from.
    """
    writers: dict[str, KeyPath] = {}
    for name, spec in ctx.data.get("blocks", {}).items():
        path = ("blocks", name)
        if not ctx.name_ok("block", name, path):
            continue
        if "type" not in spec:
            continue  # reported by the schema pass
        try:
            cls = resolve_block_type(spec.get("type", ""), ctx.folder_of((*path, "type")),
                                     st.usable, dict(st.namespaces))
        except ValueError as err:
            # With broken ST sources their FBs are unknown types; the compile errors say why.
            if not st.broken:
                ctx.diag.add((*path, "type"), str(err))
            continue
        except StCompileError as err:
            ctx.diag.issues.extend(err.issues)
            continue
        task = ctx.task_of(path, spec.get("task"))
        params = check_params(ctx, cls, spec, path)
        inputs, in_shapes = check_wires(ctx, cls, spec.get("inputs", {}), "input", path)
        outputs, out_shapes = check_wires(ctx, cls, spec.get("outputs", {}), "output", path)
        _check_writers(ctx, outputs, path, writers)
        shapes = {**in_shapes, **out_shapes}
        try:
            cls(name, params, shapes)
        except (ValueError, TypeError, PlcError) as err:
            ctx.diag.add((*path, "params"), f"block cannot be created: {err}")
            continue
        ctx.blocks[name] = BlockSpec(name, cls, params, shapes, inputs, outputs, task, path)


def _check_writers(ctx: CheckContext, outputs: dict[str, Wire], path: KeyPath,
                   writers: dict[str, KeyPath]) -> None:
    """Report outputs wired to input variables or to a variable another output writes.

    Parameters
    ----------
    ctx
        The shared check state.
    outputs
        The block's checked output wires.
    path
        The block.
    writers
        Where each variable written so far is written; this block's outputs are added.
    """
    for port, wire in outputs.items():
        for vname in wire.names:
            var = ctx.variables.get(vname)
            if var is not None and var.area is Area.INPUT:
                ctx.diag.add((*path, "outputs", port),
                             f"expected a memory or output variable, found the "
                             f"input {vname!r} (inputs are written by devices)")
            if vname in writers:
                loc = ctx.diag.locate(writers[vname])
                ctx.diag.add((*path, "outputs", port),
                             f"{vname!r} already has a writer "
                             f"({'.'.join(map(str, writers[vname]))} at "
                             f"{loc.file}:{loc.line}); one writer per variable")
            else:
                writers[vname] = (*path, "outputs", port)
