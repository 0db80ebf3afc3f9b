"""The IEC standard functions, compiled at their call site for the argument types:
type conversions ``X_TO_Y``, numeric (ABS, SQRT, LN, LOG, EXP, trigonometry, EXPT),
selection (MIN, MAX, LIMIT, SEL, MUX), bit shifts and rotations, strings."""

from __future__ import annotations

import itertools
import re
from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text import characters
from io_config.structured_text.conversion_code import convert_code, wrap_code
from io_config.structured_text.enum_values import enum_operand
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.typed_expr import Expr, int_result, narrowed, real_result
from io_config.structured_text.types import (
    BOOL,
    DINT,
    ELEMENTARY_NAMES,
    LREAL,
    REAL,
    TIME,
    TYPE_ALIASES,
    Elementary,
    EnumType,
    StType,
)

_CONVERSION = re.compile(r"^(?:(\w+?)_)?TO_(\w+)$")
_TYPED_TRUNC = re.compile(r"^(REAL|LREAL)_TRUNC_(\w+)$")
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
_REAL_FUNCS = {
    "SQRT": "_rt_sqrt", "LN": "_rt_ln", "LOG": "_rt_log10", "EXP": "_rt_exp",
    "SIN": "_math.sin", "COS": "_math.cos", "TAN": "_math.tan", "ASIN": "_rt_asin",
    "ACOS": "_rt_acos", "ATAN": "_math.atan",
}
#: The arithmetic operators as functions (IEC 61131-3 tables 29, 30): ADD and MUL take
#: two or more inputs, SUB and DIV two.
_OPERATOR_FUNCTIONS = {"ADD": "+", "MUL": "*", "SUB": "-", "DIV": "/"}
#: The comparisons as functions: GT(a, b, c) is a > b AND b > c; NE takes two inputs.
_COMPARISON_FUNCTIONS = {"GT": ">", "GE": ">=", "EQ": "=", "LE": "<=", "LT": "<",
                         "NE": "<>"}
#: The operators whose names are keywords, as functions (tables 28, 29): AND, OR and XOR
#: take two or more inputs (``XOR(a, b, c)`` is ``(a XOR b) XOR c``), MOD two, NOT one.
_KEYWORD_FUNCTIONS = {"AND": 2, "OR": 2, "XOR": 2, "MOD": 2, "NOT": 1}
#: Names the compiler provides, for "unknown function" checks and the README.
STANDARD_FUNCTIONS = frozenset([
    *_REAL_FUNCS, *_OPERATOR_FUNCTIONS, *_COMPARISON_FUNCTIONS, *_KEYWORD_FUNCTIONS, "ABS",
    "EXPT", "ATAN2",
    "MIN", "MAX", "LIMIT", "SEL", "MUX", "MOVE",
    "SHL", "SHR", "ROL", "ROR", "LEN", "WLEN", "LEFT", "RIGHT", "MID", "CONCAT", "FIND",
    "INSERT", "DELETE", "REPLACE", "TRUNC", "ROUND", "ADD_TIME", "SUB_TIME", "MUL_TIME",
    "DIV_TIME", "X_TO_Y conversions", "PLC_TIME", "TIME",
    "PLC_CYCLE_TIME",
])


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


class StandardCalls:
    """Compiles calls of standard functions for an :class:`OperatorCompiler`."""

    def __init__(self, exprs: OperatorCompiler) -> None:
        self.exprs = exprs
        self.ctx = exprs.ctx

    def compile(self, key: str, node: Any) -> Expr | None:
        """The call compiled, or None when ``key`` is no standard function."""
        for long_name, short in TYPE_ALIASES.items():
            key = key.replace(long_name, short)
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
            return self._convert(args[0], Elementary(conv.group(2)), node,
                                 trunc=conv.group(1) == "TRUNC")
        if key.startswith("TRUNC_") and key[6:] in ELEMENTARY_NAMES:
            args = self._args(key, node, 1)
            return self._convert(args[0], Elementary(key[6:]), node, trunc=True)
        typed_trunc = _TYPED_TRUNC.match(key)
        if typed_trunc and typed_trunc.group(2) in ELEMENTARY_NAMES and Elementary(
                typed_trunc.group(2)).is_int:
            # REAL_TRUNC_INT (IEC 61131-3 3rd ed. table 22): its input is a REAL.
            (arg,) = self._args(key, node, 1)
            src_t = Elementary(typed_trunc.group(1))
            arg = Expr(self.exprs.convert(arg, src_t, node, f"input of {key}"), src_t)
            return self._convert(arg, Elementary(typed_trunc.group(2)), node, trunc=True)
        if key in _OPERATOR_FUNCTIONS or key in _COMPARISON_FUNCTIONS:
            return self._operator_function(key, node)
        if key in _KEYWORD_FUNCTIONS:
            return self._keyword_function(key, node)
        handler = getattr(self, f"_f_{key}", None)
        if handler is None:
            if key in _REAL_FUNCS:
                (a,) = self._args(key, node, 1)
                return self._real_func(_REAL_FUNCS[key], a, node)
            return None
        result: Expr = handler(node)
        return result

    # -- arguments ---------------------------------------------------------------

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

    def _operator_function(self, key: str, node: Any) -> Expr:
        """``ADD(a, b, ...)``, ``GT(a, b, ...)``, ...: the operator applied in turn."""
        args = self._args(key, node, None)
        extensible = key in ("ADD", "MUL") or (key in _COMPARISON_FUNCTIONS and key != "NE")
        if len(args) < 2 or (len(args) > 2 and not extensible):
            raise self.ctx.error(f"{key} takes {'at least ' if extensible else ''}2 inputs, "
                                 f"found {len(args)}", node)
        if key in _OPERATOR_FUNCTIONS:
            # An enumeration's value is its base type's here, as in ``a + b``.
            args = [enum_operand(self.ctx, a, node) for a in args]
            result = args[0]
            for b in args[1:]:
                result = self.exprs.arith(_OPERATOR_FUNCTIONS[key], result, b, node)
            return result
        middle = args[1:-1]
        if any(not (a.code.isidentifier() or a.const is not None or a.deref or (
                a.var is not None and a.code == a.var.local)) for a in middle):
            # The middle inputs appear in two comparisons: they must not be computed twice
            # (a reference or p^ is read twice, as a variable is).
            raise self.ctx.error(f"{key} with more than 2 inputs needs variables or "
                                 "constants as its middle inputs", node)
        op = _COMPARISON_FUNCTIONS[key]
        parts = [self.exprs.compare(op, a, b, node) for a, b in itertools.pairwise(args)]
        # ``&``, not ``and``: a function evaluates all its inputs.
        return Expr("(" + " & ".join(p.code for p in parts) + ")", BOOL)

    def _keyword_function(self, key: str, node: Any) -> Expr:
        """``AND(a, b, ...)``, ``OR``, ``XOR``, ``MOD(a, b)``, ``NOT(a)``: the operator
        applied in turn."""
        args = self._args(key, node, None)
        least = _KEYWORD_FUNCTIONS[key]
        extensible = key in ("AND", "OR", "XOR")
        if len(args) < least or (len(args) > least and not extensible):
            raise self.ctx.error(f"{key} takes {'at least ' if extensible else ''}{least} "
                                 f"input{'s' if least > 1 else ''}, found {len(args)}", node)
        if key == "NOT":
            return self.exprs.unary("NOT", args[0], node)
        args = [enum_operand(self.ctx, a, node) for a in args]
        result = args[0]
        for b in args[1:]:
            result = (self.exprs.arith(key, result, b, node) if key == "MOD" else
                      self.exprs.logic(key, result, b, node))
        return result

    # -- conversions -------------------------------------------------------------

    def _convert(self, e: Expr, dst: Elementary, node: Any, trunc: bool = False) -> Expr:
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
            if src.is_int:
                return Expr(f"str({c})", value_t)
            if src.is_real:
                return Expr(f"_rt_real_to_string({c})", value_t)
            if src.is_time:
                return Expr(f"_rt_time_to_string({c})", value_t)
        raise self.ctx.error(f"type mismatch: cannot convert {src} to {dst}", node)

    # -- time of the task (the only clock a block has) ------------------------------

    def _f_PLC_TIME(self, node: Any, name: str = "PLC_TIME") -> Expr:
        """``PLC_TIME()``: TIME of the task clock at the start of this cycle."""
        self._args(name, node, 0)
        return Expr("ctx.now_s", TIME)

    def _f_TIME(self, node: Any) -> Expr:
        """CODESYS's ``TIME()``: the PLC's time since start, here the task clock."""
        return self._f_PLC_TIME(node, "TIME")

    def _f_PLC_CYCLE_TIME(self, node: Any) -> Expr:
        """``PLC_CYCLE_TIME()``: the task interval as a TIME."""
        self._args("PLC_CYCLE_TIME", node, 0)
        return Expr("ctx.dt_s", TIME)

    def _f_TRUNC(self, node: Any) -> Expr:
        (a,) = self._args("TRUNC", node, 1)
        return self._convert(a, DINT, node, trunc=True)

    def _time_function(self, key: str, op: str, node: Any) -> Expr:
        """``ADD_TIME``, ``SUB_TIME`` (two TIMEs), ``MUL_TIME``, ``DIV_TIME`` (a TIME and a
        number): IEC 61131-3 table 30, the operators on TIME."""
        a, b = self._args(key, node, 2)
        second_is_time = key in ("ADD_TIME", "SUB_TIME")
        for e, want_time in ((a, True), (b, second_is_time)):
            is_time = isinstance(e.type, Elementary) and e.type.name == "TIME"
            numeric = isinstance(e.type, Elementary) and e.type.is_numeric
            if is_time != want_time or not (is_time or numeric):
                raise self.ctx.error(f"type mismatch: {key} needs (TIME, "
                                     f"{'TIME' if second_is_time else 'ANY_NUM'}), found "
                                     f"{a.type} and {b.type}", node)
        return self.exprs.arith(op, a, b, node)

    def _f_ADD_TIME(self, node: Any) -> Expr:
        return self._time_function("ADD_TIME", "+", node)

    def _f_SUB_TIME(self, node: Any) -> Expr:
        return self._time_function("SUB_TIME", "-", node)

    def _f_MUL_TIME(self, node: Any) -> Expr:
        return self._time_function("MUL_TIME", "*", node)

    def _f_DIV_TIME(self, node: Any) -> Expr:
        return self._time_function("DIV_TIME", "/", node)

    def _f_ROUND(self, node: Any) -> Expr:
        (a,) = self._args("ROUND", node, 1)
        self._number(a, node, "ROUND")
        return Expr(f"float(_rt_round_half_away({a.code}))", LREAL)

    # -- numeric -----------------------------------------------------------------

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

    # -- bit strings ------------------------------------------------------------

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

    # -- strings ----------------------------------------------------------------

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


def _wrapped_const(value: Any, t: Elementary) -> int | None:
    """A constant integer narrowed to ``t`` (None when it is not one)."""
    if not isinstance(value, int) or isinstance(value, bool):
        return None
    from function_blocks.st_runtime.integers import wrap
    return wrap(value, t.bits, t.signed)


#: Names bound in every generated module for the helpers above.
def _enum_base(t: StType) -> StType:
    """A (non-strict) enumeration's base type; any other type itself."""
    return t.base if isinstance(t, EnumType) and not t.strict else t


#: DT_TO_DATE, DT_TO_TOD, DATE_TO_DT (Beckhoff): DATE and DT count seconds since 1970,
#: TOD milliseconds since midnight; a DATE is the midnight of its day.
_CALENDAR_CONVERSIONS = {("DT", "DATE"): "_rt_dt_to_date({c})",
                         ("DT", "TOD"): "_rt_dt_to_tod({c})", ("DATE", "DT"): "{c}"}

RUNTIME_IMPORTS = """\
import math as _math
from function_blocks.st_runtime.characters import (
    code_to_character as _rt_code_to_char, first_character as _rt_first_char,
    to_single_byte as _rt_to_single_byte)
from function_blocks.st_runtime.conversions import (
    bool_to_string as _rt_bool_to_string, f32 as _rt_f32, int_to_f32 as _rt_int_to_f32,
    ms_to_time as _rt_ms_to_time, time_grid as _rt_time_grid, time_ratio as _rt_time_ratio,
    real_to_int as _rt_real_to_int, real_to_string as _rt_real_to_string,
    round_half_away as _rt_round_half_away, string_to_int as _rt_string_to_int,
    string_to_real as _rt_string_to_real, time_to_ms as _rt_time_to_ms,
    time_to_ns as _rt_time_to_ns, ns_to_time as _rt_ns_to_time,
    dt_to_date as _rt_dt_to_date, dt_to_tod as _rt_dt_to_tod,
    time_to_string as _rt_time_to_string, trunc_to_int as _rt_trunc_to_int)
from function_blocks.st_runtime.integers import (
    idiv as _rt_idiv, imod as _rt_imod, rol as _rt_rol, ror as _rt_ror, sar as _rt_sar,
    shl as _rt_shl, shr as _rt_shr)
from function_blocks.st_runtime.numeric_functions import (
    acos as _rt_acos, asin as _rt_asin, exp as _rt_exp, expt as _rt_expt, limit as _rt_limit,
    ln as _rt_ln, log10 as _rt_log10, mux as _rt_mux, sqrt as _rt_sqrt)
from function_blocks.st_runtime.strings import (
    delete as _rt_delete, find as _rt_find, insert as _rt_insert, left as _rt_left,
    mid as _rt_mid, replace as _rt_replace, right as _rt_right)
from function_blocks.st_runtime.st_block import (
    StFunctionBlock as _StFunctionBlock, out_of_bounds as _rt_oob, index_offset as _rt_index,
    st_error as _rt_st_error, no_instance as _rt_no_instance, init_context as _rt_init_ctx,
    with_init_args as _rt_with_init_args, copy_instance as _rt_copy_instance)
from runtime.function_block import Input as _Input, Output as _Output, Param as _Param
from runtime.iec_types import IecType as _IecType
"""
