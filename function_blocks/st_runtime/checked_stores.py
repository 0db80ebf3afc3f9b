"""Run-time helpers of compiled ST for stores the standard constrains or that happen
inside an expression: subrange checks, and stores of a FUNCTION's outputs into array
elements.

IEC 61131-3 (subrange data types) makes a value outside a subrange an error; the
compiled code calls :func:`in_subrange` where a stored value can leave it, and the
block's error handler turns the exception into an ``StRuntimeError`` naming the ST file
and line, as it does for an array index out of its bounds.
"""

from __future__ import annotations

from typing import Any


class SubrangeViolation(ValueError):
    """A value stored in a subrange variable lies outside the subrange."""

    #: What :func:`~function_blocks.st_runtime.st_block.st_error` calls this error.
    st_kind = "value out of range"


def unchecked_subrange(value: int, low: int, high: int, type_text: str) -> int:
    """``value`` as it is: TwinCAT stores a value outside a subrange unless the project
    has the POUs for implicit checks (``CheckRangeSigned``, ``CheckRangeUnsigned``);
    the code of a TwinCAT file without them calls this instead of :func:`in_subrange`."""
    return value


def in_subrange(value: int, low: int, high: int, type_text: str) -> int:
    """``value`` when ``low <= value <= high``.

    Parameters
    ----------
    value
        The integer being stored (already narrowed to the subrange's base type).
    low, high
        The subrange's bounds, inclusive.
    type_text
        The subrange type as written (``INT(0..100)``), for the message.

    Raises
    ------
    SubrangeViolation
        When the value is outside the bounds.
    """
    if low <= value <= high:
        return value
    raise SubrangeViolation(f"{value} outside {type_text}")


def store_item(container: Any, index: Any, value: Any) -> None:
    """``container[index] = value`` as an expression (a FUNCTION's output stored in an
    array element right after the call, inside the expression that called it)."""
    container[index] = value
