"""The bit-string standard functions: the shifts SHL, SHR and the rotations ROL,
ROR, at the width of their input's type."""

from __future__ import annotations

from typing import Any

from io_config.structured_text.conversion_code import wrap_code
from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr, narrowed
from io_config.structured_text.types import Elementary


class BitShiftCalls(StandardFamily):
    """Compiles the shifts and rotations."""

    def _shift(self, key: str, node: Any) -> Expr:
        a, n = self._args(key, node, 2)
        t = a.type
        if not (isinstance(t, Elementary) and t.is_int):
            raise self.ctx.error(f"type mismatch: {key} needs a bit string, found {t}", node)
        if not (isinstance(n.type, Elementary) and n.type.is_int):
            raise self.ctx.error(f"type mismatch: {key}'s N must be an integer, found "
                                 f"{n.type}", node)
        a = narrowed(a)  # the width of a shift is its input's type
        bits = 32 if t.name == "ANY_INT" else t.bits
        if key == "SHR" and t.signed and t.name != "ANY_INT":
            # The input is sign-extended into the 64-bit register and shifted there, so
            # the bits that come in are copies of the sign: an arithmetic shift.
            return Expr(f"_rt_sar({a.code}, {n.code})", t)
        code = f"_rt_{key.lower()}({a.code}, {n.code}, {bits})"
        return Expr(wrap_code(code, t) if t.signed and t.name != "ANY_INT" else code, t)

    def _f_SHL(self, node: Any) -> Expr:
        return self._shift("SHL", node)

    def _f_SHR(self, node: Any) -> Expr:
        return self._shift("SHR", node)

    def _f_ROL(self, node: Any) -> Expr:
        return self._shift("ROL", node)

    def _f_ROR(self, node: Any) -> Expr:
        return self._shift("ROR", node)
