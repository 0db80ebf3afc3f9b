"""The standard type conversions: ``X_TO_Y``, ``TO_Y``, ``TRUNC``, ``TRUNC_Y`` and
``REAL_TRUNC_Y``, between the elementary types (numbers, BOOL, TIME, the calendar
types, characters and strings)."""

from __future__ import annotations

import re
from typing import Any

from io_config.structured_text import characters
from io_config.structured_text.conversion_code import convert_code, wrap_code
from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import BOOL, DINT, ELEMENTARY_NAMES, Elementary, EnumType

_CONVERSION = re.compile(r"^(?:(\w+?)_)?TO_(\w+)$")
_TYPED_TRUNC = re.compile(r"^(REAL|LREAL)_TRUNC_(\w+)$")

#: DT_TO_DATE, DT_TO_TOD, DATE_TO_DT (Beckhoff): DATE and DT count seconds since 1970,
#: TOD milliseconds since midnight; a DATE is the midnight of its day.
_CALENDAR_CONVERSIONS = {("DT", "DATE"): "_rt_dt_to_date({c})",
                         ("DT", "TOD"): "_rt_dt_to_tod({c})", ("DATE", "DT"): "{c}"}


class ConversionCalls(StandardFamily):
    """Compiles the conversion functions."""

    def conversion(self, key: str, node: Any) -> Expr | None:
        """The conversion ``key`` (its type names shortened) compiled, or None when
        ``key`` names no conversion."""
        conv = _CONVERSION.match(key)
        if conv and conv.group(2) in ELEMENTARY_NAMES and (
                conv.group(1) is None or conv.group(1) in ELEMENTARY_NAMES
                or conv.group(1) == "TRUNC"):
            args = self._args(key, node, 1)
            src_name = conv.group(1)
            if src_name in ELEMENTARY_NAMES and Elementary(src_name).is_int and isinstance(
                    args[0].type, Elementary) and args[0].type.is_int:
                # INT_TO_DINT has an INT input: a 64-bit intermediate is narrowed there.
                src_t = Elementary(src_name)
                arg = args[0]
                args[0] = Expr(self.exprs.convert(arg, src_t, node, f"input of {key}"),
                               src_t, const=_wrapped_const(arg.const, src_t))
            return self.convert(args[0], Elementary(conv.group(2)), node,
                                trunc=conv.group(1) == "TRUNC")
        if key.startswith("TRUNC_") and key[6:] in ELEMENTARY_NAMES:
            args = self._args(key, node, 1)
            return self.convert(args[0], Elementary(key[6:]), node, trunc=True)
        typed_trunc = _TYPED_TRUNC.match(key)
        if typed_trunc and typed_trunc.group(2) in ELEMENTARY_NAMES and Elementary(
                typed_trunc.group(2)).is_int:
            # REAL_TRUNC_INT (IEC 61131-3 3rd ed. table 22): its input is a REAL.
            (arg,) = self._args(key, node, 1)
            src_t = Elementary(typed_trunc.group(1))
            arg = Expr(self.exprs.convert(arg, src_t, node, f"input of {key}"), src_t)
            return self.convert(arg, Elementary(typed_trunc.group(2)), node, trunc=True)
        return None

    def _f_TRUNC(self, node: Any) -> Expr:
        (a,) = self._args("TRUNC", node, 1)
        return self.convert(a, DINT, node, trunc=True)

    def convert(self, e: Expr, dst: Elementary, node: Any, trunc: bool = False) -> Expr:
        """``e`` converted to ``dst`` as ``X_TO_Y`` does; ``trunc``: a real is truncated
        toward zero (``TRUNC``), not rounded."""
        src = e.type
        if isinstance(src, EnumType):
            src = Elementary("INT")
        if not isinstance(src, Elementary):
            raise self.ctx.error(f"type mismatch: cannot convert {src} to {dst}", node)
        c = e.code
        if dst.name == "LWORD" or dst.name == "ULINT":
            dst = Elementary(dst.name)
        calendar = _CALENDAR_CONVERSIONS.get((src.name, dst.name))
        if calendar is not None:
            return Expr(calendar.format(c=c), dst)
        if characters.involved(src, dst):
            converted = characters.conversion_code(c, src, dst)
            if converted is None:
                raise self.ctx.error(f"type mismatch: cannot convert {src} to {dst}", node)
            return Expr(*converted)
        if dst.is_int:
            if src.is_real:
                fn = "_rt_trunc_to_int" if trunc else "_rt_real_to_int"
                return Expr(f"{fn}({c}, {dst.bits}, {dst.signed})", dst)
            if src.is_int:
                return Expr(convert_code(c, src, dst, e.const, e.int_range()), dst)
            if src.is_bool:
                return Expr(f"int({c})", dst)
            if src.is_time:  # TIME counts ms, LTIME ns
                fn = "_rt_time_to_ns" if src.name == "LTIME" else "_rt_time_to_ms"
                return Expr(wrap_code(f"{fn}({c})", dst), dst)
            if src.is_string:
                return Expr(f"_rt_string_to_int({c}, {dst.bits}, {dst.signed})", dst)
        if dst.is_real:
            if src.is_int:
                return Expr(convert_code(c, src, dst, e.const, e.int_range()), dst)
            if src.is_time:
                # milliseconds (LTIME: nanoseconds), not rounded: TIME is float s
                code = f"({c} * {'1e9' if src.name == 'LTIME' else '1000.0'})"
            elif src.is_bool:
                code = f"float({c})"
            elif src.is_string:
                code = f"_rt_string_to_real({c})"
            else:
                code = f"float({c})"
            return Expr(f"_rt_f32({code})" if dst.name == "REAL" else code, dst)
        if dst.is_bool:
            if src.is_string:
                return Expr(f"({c}.strip().upper() == 'TRUE')", BOOL)
            return Expr(f"({c} != 0)", BOOL)
        if dst.is_time:
            if src.is_time:
                return Expr(c, dst)
            if src.is_numeric:
                fn = "_rt_ns_to_time" if dst.name == "LTIME" else "_rt_ms_to_time"
                return Expr(f"{fn}({c})", dst)
        if dst.is_string:
            value_t = Elementary(dst.name)  # of unknown length: storing it truncates it
            if src.is_string:
                return Expr(c, value_t)
            if src.is_bool:
                return Expr(f"_rt_bool_to_string({c})", value_t)
            calendar = {"DATE": "_rt_date_to_string", "DT": "_rt_dt_to_string",
                        "TOD": "_rt_tod_to_string"}.get(src.name)
            if calendar is not None:
                return Expr(f"{calendar}({c})", value_t)
            if src.is_int:
                return Expr(f"str({c})", value_t)
            if src.is_real:
                fn = "_rt_single_to_string" if src.name == "REAL" else "_rt_real_to_string"
                return Expr(f"{fn}({c})", value_t)
            if src.is_time:
                fn = "_rt_ltime_to_string" if src.name == "LTIME" else "_rt_time_to_string"
                return Expr(f"{fn}({c})", value_t)
        raise self.ctx.error(f"type mismatch: cannot convert {src} to {dst}", node)


def _wrapped_const(value: Any, t: Elementary) -> int | None:
    """A constant integer narrowed to ``t`` (None when it is not one)."""
    if not isinstance(value, int) or isinstance(value, bool):
        return None
    from function_blocks.st_runtime.integers import wrap
    return wrap(value, t.bits, t.signed)
