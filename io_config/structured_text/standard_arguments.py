"""What every family of standard functions shares: what it needs of the expression
compiler, and its arguments by position or by formal name (the IEC names, and
TwinCAT's names of the string functions)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import Elementary, EnumType, StType

#: The IEC formal names of the inputs, in their order (``LIMIT(MN := 0, IN := x, MX := 9)``).
_FORMALS: dict[str, tuple[str, ...]] = {
    "LIMIT": ("MN", "IN", "MX"), "SEL": ("G", "IN0", "IN1"),
    "LEFT": ("IN", "L"), "RIGHT": ("IN", "L"), "MID": ("IN", "L", "P"),
    "FIND": ("IN1", "IN2"), "INSERT": ("IN1", "IN2", "P"), "DELETE": ("IN", "L", "P"),
    "REPLACE": ("IN1", "IN2", "L", "P"), "SHL": ("IN", "N"), "SHR": ("IN", "N"),
    "ROL": ("IN", "N"), "ROR": ("IN", "N"), "EXPT": ("IN1", "IN2"), "ATAN2": ("Y", "X"),
}
#: TwinCAT's formal names of the string functions (Beckhoff Infosys, Tc2_Standard: e.g.
#: ``FUNCTION REPLACE : STRING(255)`` with ``STR1, STR2 : STRING(255); L, P : INT``),
#: accepted beside the IEC names above: ``CONCAT(STR1 := a, STR2 := b)``.
_TWINCAT_FORMALS: dict[str, tuple[str, ...]] = {
    "LEN": ("STR",), "WLEN": ("STR",), "LEFT": ("STR", "SIZE"), "RIGHT": ("STR", "SIZE"),
    "MID": ("STR", "LEN", "POS"), "FIND": ("STR1", "STR2"), "CONCAT": ("STR1", "STR2"),
    "INSERT": ("STR1", "STR2", "POS"), "DELETE": ("STR", "LEN", "POS"),
    "REPLACE": ("STR1", "STR2", "L", "P"),
}


class OperatorCompiler(Protocol):
    """What the standard functions need of the expression compiler
    (:class:`~io_config.structured_text.expressions.ExpressionCompiler`): its POU, its
    values, conversions and operators (``ADD(a, b, c)`` is ``a + b + c``)."""

    ctx: PouContext

    def rvalue(self, node: Any) -> Expr: ...

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str: ...

    def unary(self, op: str, e: Expr, node: Any) -> Expr: ...

    def logic(self, op: str, a: Expr, b: Expr, node: Any) -> Expr: ...

    def compare(self, op: str, a: Expr, b: Expr, node: Any) -> Expr: ...

    def arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr: ...


class StandardFamily:
    """A family of standard functions of an :class:`OperatorCompiler`: its handlers
    ``_f_NAME`` (see :meth:`handler`) and the arguments they take."""

    def __init__(self, exprs: OperatorCompiler) -> None:
        self.exprs = exprs
        self.ctx = exprs.ctx

    def handler(self, key: str) -> Callable[[Any], Expr] | None:
        """The handler of the standard function ``key`` in this family, or None."""
        found: Callable[[Any], Expr] | None = getattr(self, f"_f_{key}", None)
        return found

    def _args(self, key: str, node: Any, count: int | None) -> list[Expr]:
        formals = _FORMALS.get(key)
        values: list[Any] = []
        named: dict[str, Any] = {}
        for p in node.parameters:
            if isinstance(p, tf.OutputParameterAssignment):
                raise self.ctx.error(f"{key} has no outputs", p)
            if p.name is None:
                values.append(p.value)
            else:
                named[str(p.name.name).upper()] = p.value
        if named:
            order = formals or tuple(f"IN{i}" for i in range(1, len(named) + 1))
            twincat = _TWINCAT_FORMALS.get(key, ())
            if set(named) <= set(twincat) and not set(named) <= set(order):
                order = twincat
            if len(named) == 1 and "IN" in named and not formals:
                order = ("IN",)
            for name in order:
                if name in named:
                    values.append(named.pop(name))
            if named:
                raise self.ctx.error(f"{key} has no input {sorted(named)[0]}", node)
        if count is not None and len(values) != count:
            raise self.ctx.error(f"{key} takes {count} argument(s), found {len(values)}", node)
        return [self.exprs.rvalue(v) for v in values]

    def _number(self, e: Expr, node: Any, what: str) -> Elementary:
        t = e.type
        if isinstance(t, EnumType):
            return t.base
        if not (isinstance(t, Elementary) and t.is_numeric):
            raise self.ctx.error(f"type mismatch: {what} needs a number, found {t}", node)
        return t
