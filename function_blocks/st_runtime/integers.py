"""IEC integer semantics on Python ints: wrap-around at the type width, truncating
division, MOD with the sign of the dividend, shifts and rotations of bit strings."""

from __future__ import annotations

#: Width (bits) and signedness of each IEC integer and bit-string type.
INT_TYPES: dict[str, tuple[int, bool]] = {
    "SINT": (8, True), "INT": (16, True), "DINT": (32, True), "LINT": (64, True),
    "USINT": (8, False), "UINT": (16, False), "UDINT": (32, False), "ULINT": (64, False),
    "BYTE": (8, False), "WORD": (16, False), "DWORD": (32, False), "LWORD": (64, False),
    # Calendar types, held as CODESYS/TwinCAT do: DATE and DT in seconds since
    # 1970-01-01, TOD in milliseconds since midnight, all UDINT-wide.
    "DATE": (32, False), "DT": (32, False), "TOD": (32, False),
}


def wrap(value: int, bits: int, signed: bool) -> int:
    """``value`` reduced to ``bits`` bits, two's complement when ``signed``.

    Parameters
    ----------
    value
        Any Python int (the exact result of an operation).
    bits
        Width of the target type.
    signed
        True for SINT..LINT.
    """
    mask = (1 << bits) - 1
    if signed:
        half = 1 << (bits - 1)
        return ((value + half) & mask) - half
    return value & mask


def idiv(a: int, b: int) -> int:
    """Integer division truncating toward zero (IEC), not flooring (Python).

    Raises
    ------
    ZeroDivisionError
        When ``b`` is 0; the compiled block reports it with the ST line.
    """
    q = abs(a) // abs(b)
    return -q if (a < 0) != (b < 0) else q


def imod(a: int, b: int) -> int:
    """``a MOD b``: remainder of the truncating division, sign of ``a``.

    Raises
    ------
    ZeroDivisionError
        When ``b`` is 0.
    """
    return a - b * idiv(a, b)


def shl(value: int, n: int, bits: int) -> int:
    """Shift left by ``n`` bits within ``bits`` (bits shifted out are lost)."""
    if n >= bits:
        return 0
    return (value << n) & ((1 << bits) - 1)


def shr(value: int, n: int, bits: int) -> int:
    """Logical shift right by ``n`` bits of a ``bits``-wide bit string."""
    if n >= bits:
        return 0
    return (value & ((1 << bits) - 1)) >> n


def sar(value: int, n: int) -> int:
    """``SHR`` of a signed integer: arithmetic shift right by ``n`` (the sign is kept,
    as when the value is shifted sign-extended in a 64-bit register)."""
    if n < 0:
        raise ValueError(f"negative shift count {n}")
    return value >> n


def rol(value: int, n: int, bits: int) -> int:
    """Rotate left by ``n`` bits within ``bits``."""
    mask = (1 << bits) - 1
    v = value & mask
    n %= bits
    return ((v << n) | (v >> (bits - n))) & mask


def ror(value: int, n: int, bits: int) -> int:
    """Rotate right by ``n`` bits within ``bits``."""
    mask = (1 << bits) - 1
    v = value & mask
    n %= bits
    return ((v >> n) | (v << (bits - n))) & mask
