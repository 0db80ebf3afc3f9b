"""The string standard functions: LEN, WLEN, LEFT, RIGHT, MID, FIND, INSERT, DELETE,
REPLACE and CONCAT, of STRING or WSTRING inputs."""

from __future__ import annotations

from typing import Any

from io_config.structured_text import characters
from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import Elementary


class StringCalls(StandardFamily):
    """Compiles the string functions."""

    def _strings(self, key: str, node: Any, kinds: str) -> list[Expr]:
        args = self._args(key, node, len(kinds))
        for a, k in zip(args, kinds, strict=True):
            t = a.type
            ok = (isinstance(t, Elementary) and (t.is_string if k == "s" else t.is_int))
            if not ok:
                want = "STRING" if k == "s" else "an integer"
                raise self.ctx.error(f"type mismatch: {key} expected {want}, found {t}", node)
        int_t = Elementary("INT")
        strings = iter(self._one_kind([a for a, k in zip(args, kinds, strict=True)
                                       if k == "s"], key, node))
        # L and P are INT inputs: a 64-bit intermediate is narrowed there.
        return [next(strings) if k == "s" else Expr(
            self.exprs.convert(a, int_t, node, f"input of {key}"), int_t)
            for a, k in zip(args, kinds, strict=True)]

    def _one_kind(self, args: list[Expr], key: str, node: Any) -> list[Expr]:
        """String inputs of one kind, STRING or WSTRING (a literal takes the kind of the
        others): the function's inputs and result are of that kind."""
        variable = [a for a in args if a.const is None] or args
        kind = variable[0].type
        assert isinstance(kind, Elementary)
        out = []
        for a in args:
            if isinstance(a.type, Elementary) and a.type.name != kind.name:
                value = characters.constant_as(a.const, a.type, Elementary(kind.name))
                if value is None:
                    raise self.ctx.error(f"type mismatch: {key} of {kind.name} and "
                                         f"{a.type.name}", node)
                a = Expr(repr(value), Elementary(kind.name, len(value)), const=value)
            out.append(a)
        return out

    def _f_LEN(self, node: Any) -> Expr:
        (s,) = self._strings("LEN", node, "s")
        return Expr(f"len({s.code})", Elementary("INT"))

    def _f_WLEN(self, node: Any) -> Expr:
        """TwinCAT's LEN of a WSTRING (Tc2_Standard, WLEN); LEN takes either kind."""
        (s,) = self._strings("WLEN", node, "s")
        return Expr(f"len({s.code})", Elementary("INT"))

    def _f_LEFT(self, node: Any) -> Expr:
        s, n = self._strings("LEFT", node, "si")
        return Expr(f"_rt_left({s.code}, {n.code})", _string_value(s))

    def _f_RIGHT(self, node: Any) -> Expr:
        s, n = self._strings("RIGHT", node, "si")
        return Expr(f"_rt_right({s.code}, {n.code})", _string_value(s))

    def _f_MID(self, node: Any) -> Expr:
        s, n, p = self._strings("MID", node, "sii")
        return Expr(f"_rt_mid({s.code}, {n.code}, {p.code})", _string_value(s))

    def _f_FIND(self, node: Any) -> Expr:
        s, t = self._strings("FIND", node, "ss")
        return Expr(f"_rt_find({s.code}, {t.code})", Elementary("INT"))

    def _f_INSERT(self, node: Any) -> Expr:
        s, t, p = self._strings("INSERT", node, "ssi")
        return Expr(f"_rt_insert({s.code}, {t.code}, {p.code})", _string_value(s))

    def _f_DELETE(self, node: Any) -> Expr:
        s, n, p = self._strings("DELETE", node, "sii")
        return Expr(f"_rt_delete({s.code}, {n.code}, {p.code})", _string_value(s))

    def _f_REPLACE(self, node: Any) -> Expr:
        s, t, n, p = self._strings("REPLACE", node, "ssii")
        return Expr(f"_rt_replace({s.code}, {t.code}, {n.code}, {p.code})", _string_value(s))

    def _f_CONCAT(self, node: Any) -> Expr:
        args = self._args("CONCAT", node, None)
        for a in args:
            if not (isinstance(a.type, Elementary) and a.type.is_string):
                raise self.ctx.error(f"type mismatch: CONCAT expected STRING, found {a.type}",
                                     node)
        args = self._one_kind(args, "CONCAT", node)
        return Expr("(" + " + ".join(a.code for a in args) + ")", _string_value(args[0]))


def _string_value(s: Expr) -> Elementary:
    """The result type of a string function of ``s``: its kind, of unknown length."""
    assert isinstance(s.type, Elementary)
    return Elementary(s.type.name)
