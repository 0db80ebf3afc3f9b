"""Compile ST expressions to Python expressions with their IEC result type.

Every operator result is parenthesised, so Python's own precedence never applies: the
order is the parser's tree, which follows IEC 61131-3 (unary, **, * / MOD, + -,
< > <= >=, = <>, AND, XOR, OR). Integer intermediates are computed in 64 bits as TwinCAT
does (see :mod:`~io_config.structured_text.int_ranges`) and narrowed to a type on a
store, a typed input or a conversion; REAL results are rounded to float32 after each
operation.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from blark import transform as tf

from io_config.structured_text import characters
from io_config.structured_text.checked_store_code import checked_store
from io_config.structured_text.construct_names import describe, unsupported
from io_config.structured_text.conversion_code import convert_code, same_family
from io_config.structured_text.enum_values import enum_operand, enum_source
from io_config.structured_text.function_calls import FunctionCalls
from io_config.structured_text.interfaces import interface_value
from io_config.structured_text.literals import literal
from io_config.structured_text.operators import ARITHMETIC, COMPARISONS, OperatorTyping
from io_config.structured_text.pointer_code import pointer_value
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.standard_calls import StandardCalls
from io_config.structured_text.symbols import FunctionSig
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import (
    ANY_INT,
    Elementary,
    EnumType,
    FbType,
    InterfaceType,
    PointerType,
    StType,
    is_scalar,
)
from io_config.structured_text.variable_access import VariableAccess, shown


class ExpressionCompiler:
    """Compiles expressions of one POU (see :class:`PouContext`): the entry points and
    the dispatch on the node; variable access (:class:`VariableAccess`), operators
    (:class:`OperatorTyping`), calls (:class:`FunctionCalls`) and standard functions
    (:class:`StandardCalls`) are compiled by its parts."""

    def __init__(self, ctx: PouContext) -> None:
        self.ctx = ctx
        self.std = StandardCalls(self)
        self.access = VariableAccess(self)
        self.operators = OperatorTyping(ctx)
        self.calls = FunctionCalls(self, self.std)
        #: A REFERENCE TO variable is read as itself, not as its target (``REF=``,
        #: ``__ISVALIDREF``).
        self.raw_references = False

    # -- entry points -------------------------------------------------------------

    def rvalue(self, node: Any) -> Expr:
        """An expression as a value."""
        e = self.expr(node)
        if isinstance(e.type, FbType):
            raise self.ctx.error(f"expected a value, found the FB instance {shown(e, node)}",
                                 node)
        if e.numpy and is_scalar(e.type):
            e = Expr(_scalar_of_numpy(e.code, e.type), e.type)
        if isinstance(e.type, Elementary) and e.type.subrange is not None:
            # A subrange's value is of its base type: what an operation on it makes, or
            # the common type of MUX(x, ...), must not inherit its bounds.
            e = dataclasses.replace(e, type=dataclasses.replace(e.type, subrange=None))
        return e

    def as_type(self, node: Any, target: StType, what: str = "assignment") -> str:
        """An expression converted to ``target`` (implicit IEC conversion).

        Raises
        ------
        StSemanticError
            For a type mismatch.
        """
        if isinstance(target, InterfaceType):  # an instance, not a value, may go there
            return interface_value(self.ctx, self.expr(node), target, node)
        e = self.rvalue(node)
        return self.convert(e, target, node, what)

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str:
        """``e`` converted to ``target``, or a type-mismatch error."""
        if isinstance(target, InterfaceType):
            return interface_value(self.ctx, e, target, node)
        if isinstance(target, PointerType):
            return pointer_value(self, e, target, node)
        if isinstance(e.type, PointerType):
            raise self.ctx.error(f"type mismatch in {what}: expected {target}, found "
                                 f"{e.type}", node)
        if (isinstance(target, Elementary) and target.is_bool and e.const in (0, 1)
                and isinstance(e.type, Elementary) and e.type.name == "ANY_INT"):
            return repr(bool(e.const))  # CODESYS and TwinCAT take 0 and 1 for BOOL
        e = enum_source(self.ctx, e, target, node, what)
        fitted = characters.constant_as(e.const, e.type, target)
        if fitted is not None:
            return repr(fitted)
        if not same_family(e.type, target):
            raise self.ctx.error(f"type mismatch in {what}: expected {target}, found {e.type}",
                                 node)
        code = convert_code(e.code, e.type, target, e.const, e.int_range())
        return checked_store(code, target, e.const, e.int_range(), node)

    def condition(self, node: Any, what: str) -> str:
        """A BOOL expression (IF, WHILE, ...)."""
        e = self.rvalue(node)
        if not (isinstance(e.type, Elementary) and e.type.is_bool):
            raise self.ctx.error(f"type mismatch: {what} must be BOOL, found {e.type}", node)
        return e.code

    def lvalue(self, node: Any, instance: bool = False) -> Expr:
        """An assignable location; marks a scalar variable as assigned. ``instance``:
        an FB instance is one too (the target of ``a := b``, which copies ``b``).

        Raises
        ------
        StSemanticError
            For an input, a constant, an instance's output or an expression.
        """
        if not isinstance(node, (tf.SimpleVariable, tf.MultiElementVariable)):
            raise self.ctx.error(f"cannot assign to {describe(node)}: expected a variable",
                                 node)
        e = self.expr(node, lvalue=True)
        if e.readonly:
            raise self.ctx.error(e.readonly, node)
        if isinstance(e.type, FbType) and not instance:
            raise self.ctx.error(f"cannot assign to the FB instance {shown(e, node)}", node)
        return e

    # -- dispatch ----------------------------------------------------------------

    def expr(self, node: Any, lvalue: bool = False) -> Expr:
        """An expression as it is: a value, an FB instance or an array, not yet checked
        to be a value (:meth:`rvalue`) or a location (:meth:`lvalue`)."""
        lit = None
        try:
            lit = literal(node)
        except ValueError as err:
            raise self.ctx.error(f"bad literal: {err}", node) from None
        if lit is not None:
            value, t = lit
            return Expr(repr(value), t, const=value)
        if isinstance(node, tf.ParenthesizedExpression):
            return self.expr(node.expr)
        if isinstance(node, tf.SimpleVariable):
            return self.access.simple_variable(node, lvalue)
        if isinstance(node, tf.MultiElementVariable):
            return self.access.multi_element_variable(node, lvalue)
        if isinstance(node, tf.UnaryOperation):
            return self._unary(node)
        if isinstance(node, tf.BinaryOperation):
            return self._binary(node)
        if isinstance(node, tf.FunctionCall):
            return self.call(node)
        if isinstance(node, tf.BracketedExpression):
            return self.expr(node.expression)
        if isinstance(node, tf.EnumeratedValue):
            return self.access.enumerated_value(node)
        raise self.ctx.error(unsupported(node, "in expressions"), node)

    # -- operators -------------------------------------------------------------

    def _unary(self, node: Any) -> Expr:
        return self.unary(str(node.op).upper(), self.rvalue(node.expr), node)

    def _binary(self, node: Any) -> Expr:
        op = str(node.op).upper()
        a = self.rvalue(node.left)
        b = self.rvalue(node.right)
        if op in COMPARISONS:
            return self.compare(op, a, b, node)
        a, b = enum_operand(self.ctx, a, node), enum_operand(self.ctx, b, node)
        if op in ("AND", "OR", "XOR", "AND_THEN", "OR_ELSE", "&"):
            return self.logic(op, a, b, node)
        if op in ARITHMETIC or op == "MOD":
            return self.arith(op, a, b, node)
        if op == "**":
            return self.std.expt(a, b, node)  # the operator of EXPT
        raise self.ctx.error(f"operator {op} is not supported", node)

    def unary(self, op: str, e: Expr, node: Any) -> Expr:
        """``NOT e``, ``-e`` or ``+e`` (see :meth:`OperatorTyping.unary`)."""
        return self.operators.unary(op, e, node)

    def logic(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a AND b``, ... (see :meth:`OperatorTyping.logic`)."""
        return self.operators.logic(op, a, b, node)

    def compare(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a = b``, ... (see :meth:`OperatorTyping.compare`)."""
        return self.operators.compare(op, a, b, node)

    def arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a + b``, ... (see :meth:`OperatorTyping.arith`)."""
        return self.operators.arith(op, a, b, node)

    # -- calls ----------------------------------------------------------------

    def call(self, node: Any) -> Expr:
        """A function call in an expression (see :meth:`FunctionCalls.call`)."""
        return self.calls.call(node)

    def signature_call(self, sig: FunctionSig, node: Any) -> Expr:
        """A call of the FUNCTION or METHOD of signature ``sig`` (see
        :meth:`FunctionCalls.signature_call`)."""
        return self.calls.signature_call(sig, node)


def _scalar_of_numpy(code: str, t: StType) -> str:
    if isinstance(t, Elementary):
        if t.is_bool:
            return f"bool({code})"
        if t.is_int:
            return f"int({code})"
        if t.is_string:
            return f"str({code})"
    if isinstance(t, EnumType):
        return f"int({code})"
    return f"float({code})"



__all__ = ["ANY_INT", "Expr", "ExpressionCompiler"]
