"""The operators as standard functions: ``ADD``, ``MUL``, ``SUB``, ``DIV``, the
comparisons ``GT``, ..., the keyword operators ``AND``, ``OR``, ``XOR``, ``MOD``,
``NOT``, and the TIME operators ``ADD_TIME``, ..., compiled by the expression
compiler's operators."""

from __future__ import annotations

import itertools
from typing import Any

from io_config.structured_text.enum_values import enum_operand
from io_config.structured_text.standard_arguments import StandardFamily
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import BOOL, Elementary

#: The arithmetic operators as functions (IEC 61131-3 tables 29, 30): ADD and MUL take
#: two or more inputs, SUB and DIV two.
OPERATOR_FUNCTIONS = {"ADD": "+", "MUL": "*", "SUB": "-", "DIV": "/"}
#: The comparisons as functions: GT(a, b, c) is a > b AND b > c; NE takes two inputs.
COMPARISON_FUNCTIONS = {"GT": ">", "GE": ">=", "EQ": "=", "LE": "<=", "LT": "<",
                        "NE": "<>"}
#: The operators whose names are keywords, as functions (tables 28, 29): AND, OR and XOR
#: take two or more inputs (``XOR(a, b, c)`` is ``(a XOR b) XOR c``), MOD two, NOT one.
KEYWORD_FUNCTIONS = {"AND": 2, "OR": 2, "XOR": 2, "MOD": 2, "NOT": 1}


class OperatorCalls(StandardFamily):
    """Compiles the operators called as functions."""

    def operator_function(self, key: str, node: Any) -> Expr:
        """``ADD(a, b, ...)``, ``GT(a, b, ...)``, ...: the operator applied in turn."""
        args = self._args(key, node, None)
        extensible = key in ("ADD", "MUL") or (key in COMPARISON_FUNCTIONS and key != "NE")
        if len(args) < 2 or (len(args) > 2 and not extensible):
            raise self.ctx.error(f"{key} takes {'at least ' if extensible else ''}2 inputs, "
                                 f"found {len(args)}", node)
        if key in OPERATOR_FUNCTIONS:
            # An enumeration's value is its base type's here, as in ``a + b``.
            args = [enum_operand(self.ctx, a, node) for a in args]
            result = args[0]
            for b in args[1:]:
                result = self.exprs.arith(OPERATOR_FUNCTIONS[key], result, b, node)
            return result
        middle = args[1:-1]
        if any(not (a.code.isidentifier() or a.const is not None or a.deref or (
                a.var is not None and a.code == a.var.local)) for a in middle):
            # The middle inputs appear in two comparisons: they must not be computed twice
            # (a reference or p^ is read twice, as a variable is).
            raise self.ctx.error(f"{key} with more than 2 inputs needs variables or "
                                 "constants as its middle inputs", node)
        op = COMPARISON_FUNCTIONS[key]
        parts = [self.exprs.compare(op, a, b, node) for a, b in itertools.pairwise(args)]
        # ``&``, not ``and``: a function evaluates all its inputs.
        return Expr("(" + " & ".join(p.code for p in parts) + ")", BOOL)

    def keyword_function(self, key: str, node: Any) -> Expr:
        """``AND(a, b, ...)``, ``OR``, ``XOR``, ``MOD(a, b)``, ``NOT(a)``: the operator
        applied in turn."""
        args = self._args(key, node, None)
        least = KEYWORD_FUNCTIONS[key]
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
