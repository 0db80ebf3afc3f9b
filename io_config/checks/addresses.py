"""The direct-address check across all variables: sizes match types, no overlaps.

It runs after the devices check, so the addresses of device variables are compared
with the declared ones too.
"""

from __future__ import annotations

from io_config.checks.context import CheckContext
from runtime.process_image import Variable
from runtime.schema_walk import KeyPath


def check_addresses(ctx: CheckContext) -> None:
    """Report addresses whose size differs from their type's and addresses that overlap.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.variables`` and ``ctx.var_paths``.
    """
    seen: list[tuple[Variable, KeyPath]] = []
    for name, var in ctx.variables.items():
        if var.address is None:
            continue
        if var.address.size_bits != var.iec_type.size_bits:
            ctx.diag.add((*ctx.var_paths[name], "address"),
                         f"expected a {var.iec_type.size_bits}-bit address for "
                         f"{var.iec_type.value}, found {var.address}")
        count = var.shape[0] if var.shape else 1
        for other, opath in seen:
            assert other.address is not None
            ocount = other.shape[0] if other.shape else 1
            if var.address.overlaps(other.address, count, ocount):
                loc = ctx.diag.locate(opath)
                ctx.diag.add((*ctx.var_paths[name], "address"),
                             f"address {var.address} overlaps {other.address} of "
                             f"{other.name} ({loc.file}:{loc.line})")
        seen.append((var, ctx.var_paths[name]))
