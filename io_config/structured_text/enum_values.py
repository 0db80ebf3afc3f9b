"""Enumeration values where an integer is expected, as TwinCAT converts them.

An enumeration's values are integers of its base type (``(a := 1, b := 5) DINT``; INT
when none is given). TwinCAT converts a value to its base type where an integer is
expected (an operand of an arithmetic, bitwise or unary operator; a store in an integer
variable or input) and converts an integer to the enumeration on a store, unless the
type has ``{attribute 'strict'}``: then arithmetic on its values and storing an
integer in it are errors, except a constant that is one of its values (Beckhoff
Infosys, "Enumerations", attribute 'strict').
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import EnumType, StType


def as_base(e: Expr) -> Expr:
    """An enumeration-typed expression as an integer of its base type."""

    assert isinstance(e.type, EnumType)
    return Expr(e.code, e.type.base, const=e.const)


def enum_operand(ctx: PouContext, e: Expr, where: Any) -> Expr:
    """``e`` as an operand of an operator: an enumeration value becomes its base type's
    integer (refused for a strict enumeration).

    Raises
    ------
    StSemanticError
        For a value of a strict enumeration.
    """
    if not isinstance(e.type, EnumType):
        return e
    if e.type.strict:
        raise ctx.error(f"operators do not apply to values of the strict enumeration "
                        f"{e.type} ({{attribute 'strict'}})", where)
    return as_base(e)


def enum_source(ctx: PouContext, e: Expr, target: StType, where: Any, what: str) -> Expr:
    """``e`` ready to be converted to ``target``: an enumeration value stored in anything
    but an enumeration becomes its base type's integer; an integer stored in a strict
    enumeration must be a constant that is one of its values.

    Raises
    ------
    StSemanticError
        For an integer stored in a strict enumeration.
    """
    if isinstance(e.type, EnumType) and not isinstance(target, EnumType):
        return as_base(e)
    if not (isinstance(target, EnumType) and target.strict) or e.type is target:
        return e
    if isinstance(e.const, int) and e.const in target.values.values():
        return e  # a constant that is one of its values
    raise ctx.error(f"type mismatch in {what}: the strict enumeration {target} "
                    f"({{attribute 'strict'}}) takes only its own values, found {e.type}",
                    where)
