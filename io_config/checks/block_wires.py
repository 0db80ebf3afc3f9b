"""A block's wiring: each input and output port to variables (or a constant), type and
shape checked.

A port is wired to one variable, to ``NOT name`` (scalar BOOL inputs), to a list of
scalar variables gathered into an array, or (inputs only) to a constant.
"""

from __future__ import annotations

from typing import Any

from io_config.checks.context import CheckContext
from io_config.project_specs import Wire
from runtime.function_block import FunctionBlock, Port
from runtime.iec_types import IecType
from runtime.process_image import Variable
from runtime.schema_walk import KeyPath, describe
from runtime.value_check import finite_problem


def check_wires(ctx: CheckContext, cls: type[FunctionBlock], wiring: dict[str, Any], kind: str,
                path: KeyPath) -> tuple[dict[str, Wire], dict[str, tuple[int, ...]]]:
    """The checked wires of a block's inputs or outputs, and the shapes they give ports.

    A port of open shape takes the shape of what it is wired to.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.variables``.
    cls
        The block type.
    wiring
        The block's ``inputs`` or ``outputs``: port -> target.
    kind
        ``"input"`` or ``"output"``.
    path
        The block.
    """
    ports = cls.ports_of(kind)
    wires: dict[str, Wire] = {}
    shapes: dict[str, tuple[int, ...]] = {}
    for port_name, target in wiring.items():
        wpath = (*path, f"{kind}s", port_name)
        port = ports.get(port_name)
        if port is None:
            ctx.diag.add(wpath, f"unknown {kind} of {cls.__name__}; expected one of: "
                                f"{', '.join(sorted(ports)) or '(none)'}")
            continue
        wire = _wire(ctx, port, target, kind, wpath)
        if wire is None:
            continue
        wires[port_name] = wire
        if port.shape is None:
            if wire.gather:
                shapes[port_name] = (len(wire.names),)
            elif wire.names:
                shapes[port_name] = ctx.variables[wire.names[0]].shape
    return wires, shapes


def _wire(ctx: CheckContext, port: Port[Any], target: Any, kind: str,
          path: KeyPath) -> Wire | None:
    """The wire of one port, or None after reporting why ``target`` cannot be wired."""
    if isinstance(target, str) and target.upper().startswith("NOT "):
        if kind != "input" or port.iec_type is not IecType.BOOL or port.shape != ():
            ctx.diag.add(path, "expected NOT only on a scalar BOOL input")
            return None
        inner = _wire(ctx, port, target[4:].strip(), kind, path)
        return Wire(inner.names, negate=True) if inner else None
    if isinstance(target, str):
        return _variable_wire(ctx, port, target, path)
    if isinstance(target, list) and target and all(isinstance(t, str) for t in target):
        return _gather_wire(ctx, port, target, path)
    if kind == "input" and isinstance(target, (bool, int, float, list)):
        return _constant_wire(ctx, port, target, path)
    ctx.diag.add(path, f"expected a variable name{' or a constant' if kind == 'input' else ''}"
                       f", found {describe(target)}")
    return None


def _variable_wire(ctx: CheckContext, port: Port[Any], target: str,
                   path: KeyPath) -> Wire | None:
    """A port wired to one variable of its type and shape."""
    var = ctx.known_variable(target, path)
    if var is None:
        return None
    if not _compatible(ctx, port, var, path):
        return None
    if port.shape is None and not var.shape:
        ctx.diag.add(path, f"expected an array variable, found the scalar {target!r}")
        return None
    if port.shape and var.shape != port.shape:
        ctx.diag.add(path, f"expected a variable of shape {port.shape}, found "
                           f"{target!r} of shape {var.shape or 'scalar'}")
        return None
    if port.shape == () and var.shape:
        ctx.diag.add(path, f"expected a scalar variable, found the array {target!r}")
        return None
    return Wire((target,))


def _gather_wire(ctx: CheckContext, port: Port[Any], target: list[str],
                 path: KeyPath) -> Wire | None:
    """An array port wired to scalar variables, one per element."""
    if port.shape == ():
        ctx.diag.add(path, "expected one variable for a scalar port, found a list")
        return None
    if port.shape and len(target) != port.shape[0]:
        ctx.diag.add(path, f"expected {port.shape[0]} variables, found {len(target)}")
        return None
    ok = True
    for i, name in enumerate(target):
        var = ctx.known_variable(name, (*path, i))
        if var is None or not _compatible(ctx, port, var, (*path, i)):
            ok = False
        elif var.shape:
            ctx.diag.add((*path, i), f"expected scalar variables to gather, found "
                                     f"the array {name!r}")
            ok = False
    return Wire(tuple(target), gather=True) if ok else None


def _constant_wire(ctx: CheckContext, port: Port[Any], target: Any,
                   path: KeyPath) -> Wire | None:
    """An input port held at a constant of its type."""
    try:
        value = port.check(target)
    except (ValueError, TypeError) as err:
        ctx.diag.add(path, f"constant: {err}")
        return None
    problem = finite_problem(value, port.iec_type)
    if problem is not None:
        ctx.diag.add(path, f"constant: {problem}")
        return None
    return Wire((), constant=value)


def _compatible(ctx: CheckContext, port: Port[Any], var: Variable, path: KeyPath) -> bool:
    """Whether ``var`` has the port's type family; reported if not."""
    if _family(port.iec_type) != _family(var.iec_type):
        ctx.diag.add(path, f"expected a {port.iec_type.value} variable, found "
                           f"{var.name!r} of type {var.iec_type.value}")
        return False
    return True


def _family(t: IecType) -> str:
    """The family of an IEC type; a port takes any variable of its family (a DINT port
    an INT variable)."""
    if t is IecType.BOOL:
        return "bool"
    if t is IecType.STRING:
        return "string"
    return "real" if t.is_real else "integer" if t.is_integer else "other"
