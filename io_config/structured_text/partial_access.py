"""Bits and parts of integer variables: ``w.3``, ``w.%X3``, ``w.%B1``, ``w.%W0``, ``w.%D1``,
``w.%L0`` (IEC 61131-3 table 17), read as a value of their own type and written as a
read-modify-write of the whole variable.

Part ``n`` of width ``k`` holds bits ``n*k .. n*k + k - 1``, counted from the least
significant: ``.%B0`` is the low byte, ``.%X3`` is ``.3``. The variable's bit pattern is
two's complement for a signed type, so a part of a negative INT is its bits as they are.
"""

from __future__ import annotations

from dataclasses import dataclass

from io_config.structured_text.conversion_code import wrap_code
from io_config.structured_text.types import BOOL, Elementary

#: The type of a part of each width: BOOL for a bit, otherwise the bit string.
PART_TYPES: dict[int, Elementary] = {
    1: BOOL, 8: Elementary("BYTE"), 16: Elementary("WORD"), 32: Elementary("DWORD"),
    64: Elementary("LWORD"),
}


@dataclass(frozen=True)
class PartSelect:
    """Bits ``offset .. offset + width - 1`` of an integer variable of type ``container``
    (the target of a write)."""

    offset: int
    width: int
    container: Elementary

    def within(self, offset: int, width: int) -> PartSelect:
        """The part ``offset``/``width`` of this part (``w.%B1.3`` is bit 11 of ``w``)."""
        return PartSelect(self.offset + offset, width, self.container)


def read_code(code: str, offset: int, width: int) -> str:
    """The part of the integer ``code``: a BOOL for one bit, else an unsigned integer."""
    if width == 1:
        return f"((({code}) >> {offset}) & 1 == 1)"
    return f"((({code}) >> {offset}) & {(1 << width) - 1})"


def merged_value(code: str, part: PartSelect, value: str) -> str:
    """The new value of the variable ``code`` with ``value`` (a BOOL for one bit, else an
    integer already narrowed to the part's type) written into ``part``: its other bits
    stay, and a write of the sign bit of a signed type makes it negative or positive."""
    t = part.container
    has_sign_bit = t.signed and part.offset + part.width == t.bits
    mask = ((1 << part.width) - 1) << part.offset
    if part.width == 1:
        clear = wrap_code(f"{code} & ~{mask}", t)
        put = f"({code} | {mask})"
        if has_sign_bit:
            put = wrap_code(put, t)
        return f"({put} if {value} else {clear})"
    merged = f"({code} & ~{mask}) | ({value} << {part.offset})"
    return wrap_code(merged, t) if has_sign_bit else f"({merged})"
