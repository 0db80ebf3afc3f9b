"""The ``plc.retain`` check: retained values have a file, retained parameters exist."""

from __future__ import annotations

from io_config.checks.context import CheckContext


def check_retain(ctx: CheckContext) -> None:
    """Report retained variables or parameters without ``plc.retain.file``, and
    ``plc.retain.parameters`` entries that name no block parameter.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.variables`` and ``ctx.blocks``.
    """
    retain = ctx.data.get("plc", {}).get("retain") or {}
    path = ("plc", "retain")
    retained = [n for n, v in ctx.variables.items() if v.retain]
    if (retained or retain.get("parameters")) and not retain.get("file"):
        first = (*ctx.var_paths[retained[0]], "retain") if retained else path
        ctx.diag.add(first, "retained values need a file: set plc.retain.file")
    for i, name in enumerate(retain.get("parameters", [])):
        bname, _, pname = str(name).rpartition(".")
        spec = ctx.blocks.get(bname)
        if spec is None or pname not in spec.cls.ports_of("param"):
            ctx.diag.add((*path, "parameters", i),
                         f"expected a block parameter BLOCK.PARAM, found {name!r}")
