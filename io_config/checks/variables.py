"""The ``variables`` check: names, IEC types, areas and addresses, values and ranges.

Only what one declaration says is checked here; whether addresses fit their types and
overlap each other is :mod:`io_config.checks.addresses`, run once the devices have
added theirs.
"""

from __future__ import annotations

from typing import Any

from io_config.checks.context import CheckContext
from io_config.checks.force_annotations import is_force_annotation
from io_config.project_schema import VARIABLE, default_of
from runtime.address import Address, Area, parse_address
from runtime.iec_types import IecType, parse_type
from runtime.process_image import Variable
from runtime.schema_walk import KeyPath
from runtime.value_check import finite_problem, range_problem

_AREAS = {"input": Area.INPUT, "output": Area.OUTPUT, "memory": Area.MEMORY}


def check_variables(ctx: CheckContext) -> None:
    """Check every declared variable and add it to ``ctx.variables``.

    A variable with a bad name, type or size is left out (what wires it is then
    reported as unknown); a bad address, range or value is reported and the variable
    still added, without an address that does not parse or a value that is refused.

    Parameters
    ----------
    ctx
        The shared check state; takes from ``ctx.budget`` and fills ``ctx.variables``.
    """
    for name, spec in ctx.data.get("variables", {}).items():
        path = ("variables", name)
        if not ctx.name_ok("variable", name, path):
            continue
        if "type" not in spec:
            if not is_force_annotation(spec):
                ctx.diag.add(path, "missing required key 'type'")
            continue  # an annotation of a device's variable: check_force_annotations
        try:
            iec_type, shape = parse_type(str(spec.get("type", "")))
        except ValueError as err:
            ctx.diag.add((*path, "type"), str(err))
            continue
        too_big = ctx.budget.take(iec_type, shape)
        if too_big is not None:
            ctx.diag.add((*path, "type"), too_big)
            continue
        area = _AREAS[spec.get("area", default_of(VARIABLE, "area"))]
        address = _address(ctx, spec, area, path)
        values = _typed_values(ctx, spec, iec_type, shape, path)
        lo, hi = _range(ctx, spec, path)
        _drop_bad_values(ctx, values, iec_type, lo, hi, path)
        if "safe_value" in values and area is not Area.OUTPUT:
            ctx.diag.add((*path, "safe_value"), "expected safe_value only on output variables")
        var = Variable(name, area, iec_type, shape, values.get("initial"),
                       address=address, unit=spec.get("unit", ""), minimum=lo,
                       maximum=hi,
                       writable=bool(spec.get("writable", default_of(VARIABLE, "writable"))),
                       description=spec.get("description", ""),
                       safe_value=values.get("safe_value"),
                       retain=bool(spec.get("retain", default_of(VARIABLE, "retain"))),
                       force_allowed=spec.get("force") == "allowed")
        ctx.add_variable(var, path)


def _address(ctx: CheckContext, spec: dict[str, Any], area: Area,
             path: KeyPath) -> Address | None:
    """The variable's direct address, kept even when in the wrong area (reported)."""
    if "address" not in spec:
        return None
    try:
        address = parse_address(spec["address"])
    except ValueError as err:
        ctx.diag.add((*path, "address"), str(err))
        return None
    if address.area is not area:
        ctx.diag.add((*path, "address"),
                     f"expected an address in the {area.name.lower()} area "
                     f"(%{area.value}...), found {spec['address']!r}")
    return address


def _range(ctx: CheckContext, spec: dict[str, Any],
           path: KeyPath) -> tuple[float | None, float | None]:
    """``min`` and ``max``; neither when they contradict each other (reported)."""
    lo, hi = spec.get("min"), spec.get("max")
    if lo is not None and hi is not None and lo > hi:
        ctx.diag.add((*path, "min"), f"expected min <= max, found {lo} > {hi}")
        return None, None
    return lo, hi


def _typed_values(ctx: CheckContext, spec: dict[str, Any], iec_type: IecType,
                  shape: tuple[int, ...], path: KeyPath) -> dict[str, Any]:
    """``initial`` and ``safe_value`` as the variable's type; one that does not convert
    is reported and left out."""
    values: dict[str, Any] = {}
    for key in ("initial", "safe_value"):
        if key in spec and spec[key] is not None:
            try:
                values[key] = _typed_value(iec_type, shape, spec[key])
            except ValueError as err:
                ctx.diag.add((*path, key), str(err))
    return values


def _drop_bad_values(ctx: CheckContext, values: dict[str, Any], iec_type: IecType,
                     lo: float | None, hi: float | None, path: KeyPath) -> None:
    """Report and remove the ``values`` that are not finite or outside ``[lo, hi]``."""
    for key in list(values):
        problem = finite_problem(values[key], iec_type) or range_problem(values[key], lo, hi)
        if problem is not None:
            ctx.diag.add((*path, key), problem)
            del values[key]


def _typed_value(iec_type: IecType, shape: tuple[int, ...], value: Any) -> Any:
    """``value`` as the variable's type; a scalar given for an array fills every element."""
    if shape:
        if isinstance(value, list):
            if len(value) != shape[0]:
                raise ValueError(f"expected {shape[0]} values, found {len(value)}")
            return [iec_type.coerce(v) for v in value]
        return [iec_type.coerce(value)] * shape[0]
    return iec_type.coerce(value)
