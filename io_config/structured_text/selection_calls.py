"""The selection standard functions: MIN, MAX, LIMIT, SEL, MUX and MOVE, of the
common type of their inputs."""

from __future__ import annotations

from typing import Any

from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr, int_result, real_result
from io_config.structured_text.types import Elementary, EnumType, StType


class SelectionCalls(StandardFamily):
    """Compiles the selection functions."""

    def _common(self, args: list[Expr], node: Any, what: str) -> StType:
        t0 = args[0].type
        result: StType = t0
        for e in args[1:]:
            t = e.type
            if t is not result:  # an enumeration beside another type: its base type
                result, t = _enum_base(result), _enum_base(t)
            if isinstance(result, Elementary) and isinstance(t, Elementary):
                if result.is_numeric and t.is_numeric:
                    result = (int_result(result, t) if result.is_int and t.is_int
                              else real_result(result, t))
                    continue
                if result.name == t.name or (result.is_string and t.is_string):
                    continue
            if result == t:  # identical array or struct types (MUX of arrays)
                continue
            raise self.ctx.error(f"type mismatch in {what}: {result} and {t}", node)
        return result

    def _typed(self, args: list[Expr], t: StType, node: Any, what: str) -> list[str]:
        """The arguments passed to inputs of the common type ``t``: a 64-bit
        intermediate is narrowed there, as on any typed input."""
        return [self.exprs.convert(a, t, node, f"argument of {what}") for a in args]

    def _minmax(self, key: str, node: Any) -> Expr:
        args = self._args(key, node, None)
        if len(args) < 2:
            raise self.ctx.error(f"{key} takes at least 2 arguments", node)
        t = self._common(args, node, key)
        return Expr(f"{key.lower()}({', '.join(self._typed(args, t, node, key))})", t)

    def _f_MIN(self, node: Any) -> Expr:
        return self._minmax("MIN", node)

    def _f_MAX(self, node: Any) -> Expr:
        return self._minmax("MAX", node)

    def _f_LIMIT(self, node: Any) -> Expr:
        mn, x, mx = self._args("LIMIT", node, 3)
        t = self._common([x, mn, mx], node, "LIMIT")
        cx, cmn, cmx = self._typed([x, mn, mx], t, node, "LIMIT")
        return Expr(f"_rt_limit({cmn}, {cx}, {cmx})", t)

    def _f_SEL(self, node: Any) -> Expr:
        g, a, b = self._args("SEL", node, 3)
        if not (isinstance(g.type, Elementary) and g.type.is_bool):
            raise self.ctx.error(f"type mismatch: SEL's G must be BOOL, found {g.type}", node)
        t = self._common([a, b], node, "SEL")
        ca, cb = self._typed([a, b], t, node, "SEL")
        # Both inputs are evaluated, as the arguments of any function call are.
        return Expr(f"(({ca}, {cb})[{g.code}])", t)

    def _f_MUX(self, node: Any) -> Expr:
        args = self._args("MUX", node, None)
        if len(args) < 2:
            raise self.ctx.error("MUX takes a selector and at least one input", node)
        self._number(args[0], node, "MUX")
        t = self._common(args[1:], node, "MUX")
        inputs = self._typed(args[1:], t, node, "MUX")
        return Expr(f"_rt_mux({', '.join([args[0].code, *inputs])})", t)

    def _f_MOVE(self, node: Any) -> Expr:
        (a,) = self._args("MOVE", node, 1)
        return a


def _enum_base(t: StType) -> StType:
    """A (non-strict) enumeration's base type; any other type itself."""
    return t.base if isinstance(t, EnumType) and not t.strict else t
