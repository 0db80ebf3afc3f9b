"""Code for stores that the compiler checks or that happen inside an expression.

* **Subranges** (``TYPE Percent : INT(0..100); END_TYPE``, ``x : INT(1..10)``): IEC
  61131-3 makes a value outside a subrange an error. A constant out of range is a
  compile error; any other store whose value can leave the subrange (by the interval
  the compiler tracks) goes through ``_rt_in_subrange``, which fails at run time
  naming the ST line. In a TwinCAT file (``.TcPOU``, ...) it does so only when the
  project declares ``CheckRangeSigned`` or ``CheckRangeUnsigned`` (TwinCAT's POUs for
  implicit checks, which themselves are not called): else the value is stored as it
  is, as TwinCAT does.
* **Stores inside an expression**: a FUNCTION's ``VAR_OUTPUT`` or scalar ``VAR_IN_OUT``
  is stored right after the call, inside the expression that called it, so the store
  is an expression too: a walrus for a local, ``setattr`` for a field or a global,
  ``_rt_store_item`` for an element, a read-modify-write of the integer for a bit.
"""

from __future__ import annotations

import ast

from function_blocks.st_runtime.integers import wrap
from io_config.structured_text import int_ranges as ir
from io_config.structured_text.errors import StSemanticError
from io_config.structured_text.partial_access import PartSelect, merged_value
from io_config.structured_text.types import Elementary, StType

#: Imports of the generated module for the helpers used here and by PROGRAM access.
CHECKED_RUNTIME_IMPORTS = """\
from function_blocks.st_runtime.checked_stores import (
    in_subrange as _rt_in_subrange, store_item as _rt_store_item,
    unchecked_subrange as _rt_unchecked_subrange)
from function_blocks.st_runtime.st_program import (
    StProgram as _StProgram, program_instance as _rt_program)
"""


#: TwinCAT's POUs for implicit checks of subranges (Beckhoff Infosys, "POUs for
#: implicit checks"): without one of them in the project, TwinCAT checks no subrange at
#: run time.
RANGE_CHECK_POUS = ("CHECKRANGESIGNED", "CHECKRANGEUNSIGNED")


def without_range_checks(lines: list[tuple[int, str, int]]) -> list[tuple[int, str, int]]:
    """Generated lines with their run-time subrange checks turned into plain stores,
    for the code of a TwinCAT file in a project without :data:`RANGE_CHECK_POUS`."""
    return [(level, text.replace("_rt_in_subrange(", "_rt_unchecked_subrange("), line)
            for level, text, line in lines]


def subrange_of(t: StType) -> ir.Range | None:
    """The bounds of a subrange type, None for any other type."""
    return t.subrange if isinstance(t, Elementary) else None


def checked_store(code: str, target: StType, const: object, rng: ir.Range | None,
                  where: object) -> str:
    """``code``, a value already converted to ``target``, checked against the target's
    subrange where it can leave it.

    Parameters
    ----------
    code
        The converted value's Python expression.
    target
        The type stored into; nothing is checked unless it is a subrange.
    const
        The value when known at compile time, before its narrowing to the base type
        (which happens first, as on any store: the check is of the stored value).
    rng
        An interval holding every value of ``code`` before its narrowing to the
        target's base type (None: unknown).
    where
        The node to report a constant out of range at.

    Raises
    ------
    StSemanticError
        For a constant outside the subrange.
    """
    bounds = subrange_of(target)
    if bounds is None:
        return code
    assert isinstance(target, Elementary)
    lo, hi = bounds
    if isinstance(const, int) and not isinstance(const, bool):
        value = wrap(const, target.bits, target.signed)
        if not lo <= value <= hi:
            shown = str(value) if value == const else f"{const} ({value} as {target.name})"
            raise StSemanticError(f"value {shown} outside the subrange {target}", where)
        return code
    # After the narrowing to the base type, the value is in ``rng`` only when ``rng``
    # fits the base type; a wrapped value can be anything the base type holds.
    base = ir.type_range(target)
    values = rng if rng is not None and ir.within(rng, base) else base
    if ir.within(values, bounds):
        return code
    return f"_rt_in_subrange({code}, {lo}, {hi}, {str(target)!r})"


def part_store_value(location: str, part: PartSelect, value: str) -> str:
    """The new value of the integer ``location`` with ``value`` written into its bit or
    part ``part`` (a read-modify-write, the other bits kept), checked against the
    integer's subrange if it has one."""
    return checked_store(merged_value(location, part, value), part.container, None, None,
                         None)


def store_expression(location: str, value: str) -> str:
    """An expression that stores ``value`` in the l-value ``location`` (Python text of
    a local, an attribute or a subscript, as the expression compiler makes them)."""
    node = ast.parse(location, mode="eval").body
    if isinstance(node, ast.Name):
        return f"({location} := {value})"
    if isinstance(node, ast.Attribute):
        return f"setattr({ast.unparse(node.value)}, {node.attr!r}, {value})"
    if isinstance(node, ast.Subscript):
        return (f"_rt_store_item({ast.unparse(node.value)}, {ast.unparse(node.slice)}, "
                f"{value})")
    raise ValueError(f"internal: {location!r} is not a location")
