"""The numeric standard functions: SQRT, LN, LOG, EXP, the trigonometric functions,
ABS, EXPT (and the operator ``**``), ATAN2 and ROUND."""

from __future__ import annotations

from typing import Any

from io_config.structured_text.conversion_code import wrap_code
from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr, narrowed
from io_config.structured_text.types import LREAL, REAL

#: The functions of one real input, and the Python functions that compute them.
REAL_FUNCTIONS = {
    "SQRT": "_rt_sqrt", "LN": "_rt_ln", "LOG": "_rt_log10", "EXP": "_rt_exp",
    "SIN": "_math.sin", "COS": "_math.cos", "TAN": "_math.tan", "ASIN": "_rt_asin",
    "ACOS": "_rt_acos", "ATAN": "_math.atan",
}


class NumericCalls(StandardFamily):
    """Compiles the numeric functions."""

    def real_function(self, key: str, node: Any) -> Expr:
        """``SQRT(x)``, ``SIN(x)``, ... (``key`` in :data:`REAL_FUNCTIONS`): LREAL, or
        REAL (rounded once) for a REAL input."""
        (a,) = self._args(key, node, 1)
        return self._real_func(REAL_FUNCTIONS[key], a, node)

    def _real_func(self, fn: str, a: Expr, node: Any) -> Expr:
        t = self._number(a, node, fn)
        if t.name == "REAL":
            return Expr(f"_rt_f32({fn}({a.code}))", REAL)
        return Expr(f"{fn}({a.code})", LREAL)

    def _f_ABS(self, node: Any) -> Expr:
        (a,) = self._args("ABS", node, 1)
        t = self._number(a, node, "ABS")
        a = narrowed(a)  # ABS takes its input's type, so INT is 16 bits again
        code = f"abs({a.code})"
        return Expr(wrap_code(code, t) if t.is_int and t.signed else code, t)

    def _f_EXPT(self, node: Any) -> Expr:
        a, b = self._args("EXPT", node, 2)
        return self.expt(a, b, node)

    def expt(self, a: Expr, b: Expr, node: Any) -> Expr:
        """``EXPT(a, b)`` and ``a ** b``: computed as LREAL, REAL (rounded once) when
        ``a`` is a REAL."""
        t = self._number(a, node, "EXPT")
        self._number(b, node, "EXPT")
        if t.name == "REAL":
            return Expr(f"_rt_f32(_rt_expt({a.code}, {b.code}))", REAL)
        return Expr(f"_rt_expt({a.code}, {b.code})", LREAL)

    def _f_ATAN2(self, node: Any) -> Expr:
        y, x = self._args("ATAN2", node, 2)
        return Expr(f"_math.atan2({y.code}, {x.code})", LREAL)

    def _f_ROUND(self, node: Any) -> Expr:
        (a,) = self._args("ROUND", node, 1)
        self._number(a, node, "ROUND")
        return Expr(f"float(_rt_round_half_away({a.code}))", LREAL)
