"""The compiled expression: Python code with its IEC type, and the typing rules of
binary results that the operators and the standard functions share.

Kept apart from :mod:`~io_config.structured_text.expressions` (which compiles
operators) and :mod:`~io_config.structured_text.standard_calls` (which compiles the
standard functions) so that both import it and neither imports the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from function_blocks.st_runtime.integers import wrap
from io_config.structured_text import int_ranges as ir
from io_config.structured_text.conversion_code import narrow_code, wrap_register_code
from io_config.structured_text.partial_access import PartSelect
from io_config.structured_text.types import (
    ANY_INT,
    ANY_REAL,
    LREAL,
    REAL,
    Elementary,
    EnumType,
    StType,
)

#: The names a constant's code may use besides literals: the IEEE 754 values a folded
#: REAL constant can take (``repr`` writes them ``inf``, ``-inf``, ``nan``); the
#: generated module imports them, and the compiler evaluates constants with them.
CONSTANT_NAMES: dict[str, float] = {"inf": math.inf, "nan": math.nan}


@dataclass
class Expr:
    """A compiled expression.

    Attributes
    ----------
    code
        Python expression text.
    type
        Its ST type.
    const
        The value, when known at compile time.
    numpy
        An element of a numpy port array (to convert to a Python scalar on reading).
    var
        The variable named, for l-values and checks.
    """

    code: str
    type: StType
    const: Any = None
    numpy: bool = False
    var: Any = None
    readonly: str = ""
    part: PartSelect | None = None  # l-value x.n, x.%B1: a part of integer x
    range: ir.Range | None = None  # every value of an integer; None: its type's range
    setter: str = ""  # l-value PROPERTY: the bound SET method a store calls
    deref: str = ""  # l-value ``p^`` of an elementary type: ``pointer, layout`` to store at
    #: An array element: (the array's code, the element's 0-based index code, the
    #: array's type), so that ADR of it points into the whole array.
    element_of: tuple[str, str, Any] | None = None

    def int_range(self) -> ir.Range:
        """An interval that holds every value of this integer expression."""
        if isinstance(self.const, int) and not isinstance(self.const, bool):
            return (self.const, self.const)
        if self.range is not None:
            return self.range
        if isinstance(self.type, Elementary) and self.type.is_int:
            return ir.type_range(self.type)
        if isinstance(self.type, EnumType):
            # Not its values' span: an integer stored in it may be any of the base's.
            return ir.type_range(self.type.base)
        return ir.SIGNED_64


def narrowed(e: Expr) -> Expr:
    """An integer expression narrowed to its own static type (the operand of a bit-string
    operation, whose width is its type's)."""
    t = e.type
    if not (isinstance(t, Elementary) and t.is_int) or t.name == "ANY_INT":
        return e
    if isinstance(e.const, int):
        value = wrap(e.const, t.bits, t.signed)
        return Expr(repr(value), t, const=value)
    return Expr(narrow_code(e.code, t, t, e.int_range()), t)


def register_result(code: str, t: Elementary, rng: ir.Range) -> Expr:
    """An integer intermediate of static type ``t`` whose exact values lie in ``rng``:
    wrapped to its 64-bit register only when it can overflow it."""
    reg = ir.register_range(t)
    if ir.within(rng, reg):
        return Expr(code, t, range=rng)
    return Expr(wrap_register_code(code, t), t, range=reg)


def register_const(value: int, t: Elementary) -> Expr:
    """A folded integer constant, wrapped to its 64-bit register."""
    lo, _ = ir.register_range(t)
    value = wrap(value, 64, lo < 0)
    return Expr(repr(value), t, const=value)


#: The signed type that holds both a signed and an unsigned type of one width.
_SIGNED_WIDER = {8: "INT", 16: "DINT", 32: "LINT"}


def int_result(a: Elementary, b: Elementary) -> Elementary:
    """Static type of a binary integer result: the wider operand's; a signed and an
    unsigned type of one width give the next wider signed type, which holds both
    (INT and UINT: DINT, so that MIN(INT#-5, UINT#3) is -5), LINT and ULINT a ULINT."""
    if a.name == "ANY_INT":
        return b
    if b.name == "ANY_INT":
        return a
    if a.bits != b.bits:
        return a if a.bits > b.bits else b
    if a.signed == b.signed:
        return a
    if a.bits in _SIGNED_WIDER:
        return Elementary(_SIGNED_WIDER[a.bits])
    return a if not a.signed else b


def real_result(a: Elementary, b: Elementary) -> Elementary:
    """Static type of a binary result with a real operand (or of two untyped constants):
    LREAL over REAL over the untyped kinds."""
    names = {a.name, b.name}
    if "LREAL" in names:
        return LREAL
    if "REAL" in names:
        return REAL
    if a.is_int and b.is_int:
        return ANY_INT
    if names <= {"ANY_REAL", "ANY_INT"}:
        return ANY_REAL
    return LREAL
