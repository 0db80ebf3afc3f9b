"""``ARRAY[*]`` in the VAR_IN_OUT of a FUNCTION or METHOD, and ``LOWER_BOUND`` /
``UPPER_BOUND``.

The caller passes ``(array, bounds)``: the array by reference, as every array
VAR_IN_OUT, and its bounds ``((lo, hi), ...)`` per dimension; the callee's prologue
unpacks them (:func:`prologue_lines`) into the array's local and ``_b_<local>``, which
its indexing and the bound functions read.
"""

from __future__ import annotations

from typing import Any, Protocol

from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import VarInfo, VarKind
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import ArrayType, Elementary, StType

_DINT = Elementary("DINT")


class BoundCompiler(Protocol):
    """What the bound functions need of the expression compiler."""

    ctx: PouContext

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def rvalue(self, node: Any) -> Expr: ...


def bounds_name(e: Expr) -> str:
    """The local holding the bounds of the ARRAY[*] ``e``."""
    return f"_b_{e.code}"


def open_index(e: Expr, k: int, index: str) -> str:
    """Offset code of ``index`` in dimension ``k`` (from 0) of the ARRAY[*] ``e``."""
    b = bounds_name(e)
    return f"_rt_index({index}, {b}[{k}][0], {b}[{k}][1])"


def open_argument(ctx: PouContext, e: Expr, param: ArrayType, name: str, node: Any) -> str:
    """``(array, bounds)`` of an array passed to the ARRAY[*] VAR_IN_OUT ``name``."""
    t = e.type
    if not (isinstance(t, ArrayType) and str(t.elem) == str(param.elem)
            and len(t.bounds) == len(param.bounds)):
        raise ctx.error(f"type mismatch in VAR_IN_OUT {name}: expected {param}, found "
                        f"{t}", node)
    if t.open:  # passed on: the same bounds
        return f"({e.code}, {bounds_name(e)})"
    return f"({e.code}, {t.bounds!r})"


def prologue_lines(variables: list[VarInfo], level: int) -> list[tuple[int, str, int]]:
    """The callee's unpacking of its ARRAY[*] in-outs."""
    return [(level, f"{v.local}, _b_{v.local} = {v.local}", v.line) for v in variables
            if v.kind is VarKind.INOUT and isinstance(v.type, ArrayType) and v.type.open]


def bound_call(exprs: BoundCompiler, key: str, node: Any) -> Expr | None:
    """``LOWER_BOUND(arr, dim)`` / ``UPPER_BOUND(arr, dim)``: a DINT, a constant for an
    array of fixed bounds; None for another name."""
    if key not in ("LOWER_BOUND", "UPPER_BOUND"):
        return None
    ctx = exprs.ctx
    params = list(node.parameters)
    if len(params) != 2 or any(getattr(p, "name", None) is not None for p in params):
        raise ctx.error(f"{key} takes two arguments: an array and a dimension (from 1)",
                        node)
    arr = exprs.expr(params[0].value)
    t: StType = arr.type
    if not isinstance(t, ArrayType):
        raise ctx.error(f"{key} needs an array, found {t}", params[0].value)
    dim = exprs.rvalue(params[1].value)
    if not isinstance(dim.const, int) or not 1 <= dim.const <= len(t.bounds):
        raise ctx.error(f"{key}: the dimension must be a constant 1..{len(t.bounds)}",
                        params[1].value)
    side = 0 if key == "LOWER_BOUND" else 1
    if t.open:
        return Expr(f"{bounds_name(arr)}[{dim.const - 1}][{side}]", _DINT)
    value = t.bounds[dim.const - 1][side]
    return Expr(repr(value), _DINT, const=value)
