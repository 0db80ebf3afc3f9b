"""The ST operators and their typing rules: NOT and unary minus, the logic operators,
comparisons and arithmetic (with TwinCAT's 64-bit integer intermediates, REAL rounded
to float32 after each operation, and TIME, DT, DATE and TOD arithmetic).

Every result is parenthesised, so Python's own precedence never applies. Constant
operands are folded, so that a VAR CONSTANT or a CASE label may be an expression.
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text import characters
from io_config.structured_text import int_ranges as ir
from io_config.structured_text.conversion_code import convert_code, same_family, wrap_code
from io_config.structured_text.enum_values import enum_operand
from io_config.structured_text.interfaces import interface_compare
from io_config.structured_text.pointer_code import pointer_arith, pointer_compare
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.typed_expr import (
    CONSTANT_NAMES,
    Expr,
    int_result,
    narrowed,
    real_result,
    register_const,
    register_result,
)
from io_config.structured_text.types import (
    BOOL,
    TIME,
    ArrayType,
    Elementary,
    EnumType,
    StructType,
    StType,
)

#: The arithmetic operators (``MOD`` apart) and their Python symbols.
ARITHMETIC = {"+": "+", "-": "-", "*": "*", "/": "/"}
#: The comparison operators and their Python symbols.
COMPARISONS = {"=": "==", "<>": "!=", "<": "<", ">": ">", "<=": "<=", ">=": ">="}


class OperatorTyping:
    """Types and compiles the operators applied to compiled operands, in one POU."""

    def __init__(self, ctx: PouContext) -> None:
        self.ctx = ctx

    def unary(self, op: str, e: Expr, node: Any) -> Expr:
        """``NOT e``, ``-e`` or ``+e`` (also the function ``NOT(e)``)."""
        e = enum_operand(self.ctx, e, node)
        t = e.type
        if op == "NOT":
            if isinstance(t, Elementary) and t.is_bool:
                return Expr(f"(not {e.code})", BOOL,
                            const=None if e.const is None else not e.const)
            if isinstance(t, Elementary) and t.is_int:
                # A bit-string operation: at the width of the operand's type.
                e = narrowed(e)
                if t.signed:
                    code = f"(~{e.code})"
                    return Expr(code, t, const=None if e.const is None else ~e.const)
                mask = (1 << t.bits) - 1
                return Expr(f"({e.code} ^ {mask})", t,
                            const=None if e.const is None else e.const ^ mask)
            raise self.ctx.error(f"type mismatch: NOT needs BOOL or a bit string, found {t}",
                                 node)
        if not (isinstance(t, Elementary) and (t.is_numeric or t.is_time)):
            raise self.ctx.error(f"type mismatch: unary {op} needs a number, found {t}", node)
        if op == "+":
            return e
        if t.is_int:
            if e.const is not None:
                return register_const(-int(e.const), t)
            return register_result(f"(-{e.code})", t, ir.neg(e.int_range()))
        if e.const is not None:
            return Expr(repr(-e.const), t, const=-e.const)
        return Expr(f"(-{e.code})", t)

    def logic(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a AND b``, ``OR``, ``XOR``, ``AND_THEN``, ``OR_ELSE``, ``&`` (also the
        functions ``AND(a, b, ...)``, ...)."""
        ta, tb = a.type, b.type
        both_bool = isinstance(ta, Elementary) and ta.is_bool and isinstance(
            tb, Elementary) and tb.is_bool
        if op in ("AND_THEN", "OR_ELSE"):
            if not both_bool:
                raise self.ctx.error(f"type mismatch: {op} needs BOOL operands, found "
                                     f"{ta} and {tb}", node)
            py = "and" if op == "AND_THEN" else "or"
            return Expr(f"({a.code} {py} {b.code})", BOOL)
        sym = {"AND": "&", "&": "&", "OR": "|", "XOR": "^"}[op]
        if both_bool:
            # & | ^ evaluate both operands as the standard says (calls have effects).
            return Expr(f"({a.code} {sym} {b.code})", BOOL, const=_fold(sym, a, b))
        if isinstance(ta, Elementary) and ta.is_int and isinstance(tb, Elementary) and \
                tb.is_int:
            t = int_result(ta, tb)
            folded = _fold(sym, a, b)
            if folded is not None:
                return register_const(folded, t)
            return register_result(f"({a.code} {sym} {b.code})", t,
                                   ir.bitwise(sym, a.int_range(), b.int_range()))
        raise self.ctx.error(f"type mismatch: {op} needs two BOOL or two bit strings, found "
                             f"{ta} and {tb}", node)

    def compare(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a = b``, ``<>``, ``<``, ... (also ``EQ(a, b)``, ...): a BOOL."""
        same = interface_compare(self.ctx, op, a, b, node)
        if same is not None:
            return same
        ptr = pointer_compare(self.ctx, COMPARISONS[op], a, b, node)
        if ptr is not None:
            return ptr
        # An enumeration beside a real is its base type's integer, as in ``e + 1.5``.
        if isinstance(b.type, Elementary) and b.type.is_real:
            a = enum_operand(self.ctx, a, node)
        if isinstance(a.type, Elementary) and a.type.is_real:
            b = enum_operand(self.ctx, b, node)
        a, b = _fitted(a, b.type), _fitted(b, a.type)
        if not same_family(a.type, b.type) or isinstance(a.type, (ArrayType, StructType)):
            raise self.ctx.error(f"type mismatch: cannot compare {a.type} with {b.type}", node)
        py = COMPARISONS[op]
        ta, tb = a.type, b.type
        if isinstance(ta, Elementary) and isinstance(tb, Elementary) and ta.is_numeric and \
                tb.is_numeric and (ta.is_real or tb.is_real):
            # Compared as numbers of the common real type: the integer or the literal
            # is converted first (REAL r = 0.1 compares r with REAL#0.1).
            t = real_result(ta, tb)
            return _folded_compare(f"({_real_operand(a, t)} {py} {_real_operand(b, t)})",
                                   a, b)
        return _folded_compare(f"({a.code} {py} {b.code})", a, b)

    def arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a + b``, ``-``, ``*``, ``/``, ``MOD`` (also ``ADD(a, b, ...)``, ...), with
        TwinCAT's 64-bit intermediates."""
        ptr = pointer_arith(self.ctx, op, a, b, node)
        if ptr is not None:
            return ptr
        ta, tb = a.type, b.type
        if not (isinstance(ta, Elementary) and isinstance(tb, Elementary)):
            raise self.ctx.error(f"type mismatch: {op} needs numbers, found {ta} and {tb}",
                                 node)
        if ta.is_time or tb.is_time:
            return self._time_arith(op, a, b, node)
        if isinstance(ta, EnumType) or not (ta.is_numeric and tb.is_numeric):
            raise self.ctx.error(f"type mismatch: {op} needs numbers, found {ta} and {tb}",
                                 node)
        if ta.is_int and tb.is_int:
            t = int_result(ta, tb)
            if op == "/":
                code = f"_rt_idiv({a.code}, {b.code})"
            elif op == "MOD":
                code = f"_rt_imod({a.code}, {b.code})"
            else:
                code = f"({a.code} {op} {b.code})"
            if a.const is not None and b.const is not None and (op not in ("/", "MOD") or
                                                                b.const != 0):
                from function_blocks.st_runtime.integers import idiv, imod
                x, y = int(a.const), int(b.const)
                if op == "+":
                    value = x + y
                elif op == "-":
                    value = x - y
                elif op == "*":
                    value = x * y
                else:
                    value = idiv(x, y) if op == "/" else imod(x, y)
                return register_const(value, t)
            if op == "-" and ta.name == tb.name and ta.name in ("DT", "DATE", "TOD"):
                scale = "1000.0" if ta.name == "TOD" else "1.0"
                return Expr(f"(({a.code} - {b.code}) / {scale})", TIME)
            interval = {"+": ir.add, "-": ir.sub, "*": ir.mul, "/": ir.div, "MOD": ir.mod}[op]
            return register_result(code, t, interval(a.int_range(), b.int_range()))
        if op == "MOD":
            raise self.ctx.error(f"type mismatch: MOD needs integers, found {ta} and {tb}",
                                 node)
        t = real_result(ta, tb)
        # Each operand is first converted to the result's type (an integer or a literal
        # in a REAL operation becomes a REAL), then the operation is rounded once.
        ca, cb = _real_operand(a, t), _real_operand(b, t)
        code = f"({ca} {op} {cb})"
        fx = fy = None
        if a.const is not None and b.const is not None:
            fx, fy = (float(eval(ca, dict(CONSTANT_NAMES))),  # reprs of two numbers
                      float(eval(cb, dict(CONSTANT_NAMES))))
        if fx is not None and fy is not None and not (op == "/" and fy == 0.0):
            # (a divisor that is 0 as a REAL, REAL#1E-50 too, fails at run time)
            folded = (fx + fy if op == "+" else fx - fy if op == "-" else
                      fx * fy if op == "*" else fx / fy)
            if t.name == "REAL":
                from function_blocks.st_runtime.conversions import f32
                folded = f32(folded)
            return Expr(repr(folded), t, const=folded)
        if t.name == "REAL":
            code = f"_rt_f32{code}"
        return Expr(code, t)

    def _time_arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        ta, tb = a.type, b.type
        assert isinstance(ta, Elementary) and isinstance(tb, Elementary)
        t = ta if ta.is_time else tb
        if op in ("+", "-") and ta.name in ("DT", "DATE", "TOD") and tb.is_time:
            # DT and DATE count seconds, TOD milliseconds (see integers.INT_TYPES).
            scale = "1000.0" if ta.name == "TOD" else "1.0"
            return Expr(wrap_code(f"int({a.code} {op} {b.code} * {scale})", ta), ta)
        # A TIME is held in seconds on the nanosecond grid: each result is put back on
        # it, so that T#100ms * 3 = T#300ms and T#0.1s + T#0.2s = T#0.3s hold.
        if op in ("+", "-") and ta.is_time and tb.is_time:
            return Expr(f"_rt_time_grid({a.code} {op} {b.code})", t)
        if op == "*" and (ta.is_time != tb.is_time) and (ta.is_numeric or tb.is_numeric):
            return Expr(f"_rt_time_grid({a.code} * {b.code})", t)
        if op == "/" and ta.is_time and tb.is_numeric:
            return Expr(f"_rt_time_grid({a.code} / {b.code})", t)
        if op == "/" and ta.is_time and tb.is_time:
            # TIME / TIME: the quotient of the two counts, truncated toward zero.
            return Expr(f"_rt_time_ratio({a.code}, {b.code})", Elementary("DINT"))
        raise self.ctx.error(f"type mismatch: {ta} {op} {tb} is not defined", node)



def _fitted(e: Expr, t: StType) -> Expr:
    """``e``, or the string constant ``e`` as a value of the character type ``t`` when
    it fits there (``c = 'a'`` compares two CHARs)."""
    if not isinstance(t, Elementary):
        return e
    kind = Elementary(t.name)  # a comparison does not truncate to a declared length
    value = characters.constant_as(e.const, e.type, kind)
    if value is None:
        return e
    return Expr(repr(value), kind if t.is_char else Elementary(t.name, len(value)),
                const=value)


def _real_operand(e: Expr, t: Elementary) -> str:
    """Code of operand ``e`` converted to ``t``, the REAL, LREAL or ANY_REAL type of the
    operation it is an operand of."""
    src = e.type
    assert isinstance(src, Elementary)
    if t.name == "REAL":
        return convert_code(e.code, src, t, e.const, e.int_range() if src.is_int else None)
    if src.is_int:
        return repr(float(e.const)) if e.const is not None else f"float({e.code})"
    return e.code


def _fold(sym: str, a: Expr, b: Expr) -> Any:
    if a.const is None or b.const is None:
        return None
    if sym == "&":
        return a.const & b.const
    if sym == "|":
        return a.const | b.const
    return a.const ^ b.const



def _folded_compare(code: str, a: Expr, b: Expr) -> Expr:
    """A comparison, a constant when both operands are (``c : BOOL := (n - 5 = 5)`` in a
    VAR CONSTANT, a CASE label); its code is then made of the constants' reprs."""
    if a.const is None or b.const is None:
        return Expr(code, BOOL)
    try:
        value = bool(eval(code, dict(CONSTANT_NAMES)))
    except Exception:  # an operand's code that is not a plain repr: left to run time
        return Expr(code, BOOL)
    return Expr(repr(value), BOOL, const=value)
