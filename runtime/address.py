"""IEC 61131-3 direct addresses such as ``%IW10``, ``%QD4`` or ``%MX0.3``.

As in TwinCAT, the number is a byte offset whatever the size: ``%MW10`` covers bytes
10-11 and overlaps ``%MD8`` (bytes 8-11) and ``%MX11.7``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import Enum


class Area(Enum):
    """The three areas of the process image."""

    INPUT = "I"
    OUTPUT = "Q"
    MEMORY = "M"


_SIZE_BITS = {"X": 1, "B": 8, "W": 16, "D": 32, "L": 64}
_PATTERN = re.compile(r"^%([IQM])([XBWDL]?)(\d+)(?:\.(\d+))?$")


@dataclass(frozen=True)
class Address:
    """A parsed direct address.

    Attributes
    ----------
    area
        Input, output or memory.
    size_bits
        1 (X), 8 (B), 16 (W), 32 (D) or 64 (L).
    byte
        Byte offset for B/W/D/L, byte offset of the bit for X.
    bit
        Bit number 0..7 for X, else 0.
    """

    area: Area
    size_bits: int
    byte: int
    bit: int = 0

    @property
    def bit_range(self) -> tuple[int, int]:
        """Half-open range of absolute bit positions this address covers."""
        start = self.byte * 8 + self.bit
        return (start, start + self.size_bits)

    def overlaps(self, other: Address, count: int = 1, other_count: int = 1) -> bool:
        """True when the two addresses share a bit (``count`` elements for arrays)."""
        if self.area is not other.area:
            return False
        a0, a1 = self.bit_range
        b0, b1 = other.bit_range
        a1 = a0 + (a1 - a0) * count
        b1 = b0 + (b1 - b0) * other_count
        return a0 < b1 and b0 < a1

    def __str__(self) -> str:
        size = {v: k for k, v in _SIZE_BITS.items()}[self.size_bits]
        suffix = f".{self.bit}" if self.size_bits == 1 else ""
        return f"%{self.area.value}{size}{self.byte}{suffix}"


def parse_address(text: str) -> Address:
    """Parse an IEC direct address.

    Raises
    ------
    ValueError
        When ``text`` is not of the form ``%<I|Q|M><X|B|W|D|L><byte>[.<bit>]``.
    """
    m = _PATTERN.match(text.strip().upper())
    if not m:
        raise ValueError(f"expected an IEC address like %IW10, %QD4 or %MX0.3, found {text!r}")
    area_s, size_s, byte_s, bit_s = m.groups()
    size_bits = _SIZE_BITS[size_s or "X"]
    if size_bits == 1:
        if bit_s is None:
            raise ValueError(f"a bit address needs a bit number (%IX0.3), found {text!r}")
        bit = int(bit_s)
        if bit > 7:
            raise ValueError(f"bit number must be 0..7, found {bit} in {text!r}")
    else:
        if bit_s is not None:
            raise ValueError(f"only X (bit) addresses take a bit number, found {text!r}")
        bit = 0
    return Address(Area(area_s), size_bits, int(byte_s), bit)
