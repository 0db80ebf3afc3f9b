"""Sound intervals of integer values, and TwinCAT's 64-bit intermediate rule.

TwinCAT (and CODESYS on x64) compute integer expressions in the register width: an
operation's result is not wrapped at its operands' width but at 64 bits, and a value is
narrowed to a type only when it is stored, passed to a typed input or converted
explicitly (``nDWORD := nWORD + 1`` with ``nWORD = 65535`` is 65536). The compiler
tracks an interval that holds every value an integer expression can take, so that it
emits the 64-bit wrap after an operation, and the narrowing on a store, only where the
value can actually leave the range: ``a + b`` of two DINTs needs neither.
"""

from __future__ import annotations

from io_config.structured_text.types import Elementary

Range = tuple[int, int]

SIGNED_64: Range = (-(1 << 63), (1 << 63) - 1)
UNSIGNED_64: Range = (0, (1 << 64) - 1)


def type_range(t: Elementary) -> Range:
    """The values of integer type ``t`` (a literal's ANY_INT: signed 64 bits)."""
    if t.name == "ANY_INT":
        return SIGNED_64
    if t.signed:
        half = 1 << (t.bits - 1)
        return (-half, half - 1)
    return (0, (1 << t.bits) - 1)


def register_range(t: Elementary) -> Range:
    """The 64-bit register an intermediate of static type ``t`` is computed in:
    unsigned for ULINT and LWORD, signed otherwise."""
    if t.name != "ANY_INT" and t.bits == 64 and not t.signed:
        return UNSIGNED_64
    return SIGNED_64


def within(inner: Range, outer: Range) -> bool:
    """``inner`` is a sub-interval of ``outer``."""
    return outer[0] <= inner[0] and inner[1] <= outer[1]


def add(a: Range, b: Range) -> Range:
    """Interval of ``x + y``."""
    return (a[0] + b[0], a[1] + b[1])


def sub(a: Range, b: Range) -> Range:
    """Interval of ``x - y``."""
    return (a[0] - b[1], a[1] - b[0])


def mul(a: Range, b: Range) -> Range:
    """Interval of ``x * y``."""
    products = [a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]]
    return (min(products), max(products))


def _magnitude(a: Range) -> int:
    return max(abs(a[0]), abs(a[1]))


def div(a: Range, b: Range) -> Range:
    """Interval of ``x / y`` truncated toward zero: never larger than ``|x|``."""
    m = _magnitude(a)
    return (0, m) if a[0] >= 0 and b[0] >= 0 else (-m, m)


def mod(a: Range, b: Range) -> Range:
    """Interval of ``x MOD y`` (sign of ``x``, smaller than ``|y|`` and ``|x|``)."""
    m = min(_magnitude(a), max(_magnitude(b) - 1, 0))
    return (0, m) if a[0] >= 0 else (-m, m)


def neg(a: Range) -> Range:
    """Interval of ``-x``."""
    return (-a[1], -a[0])


def bitwise(op: str, a: Range, b: Range) -> Range:
    """Interval of ``x & y``, ``x | y`` or ``x ^ y`` (two's complement).

    Both operands lie in ``[-2**k, 2**k - 1]`` for the smallest such ``k``; so does the
    result, and it is not negative when neither operand is.
    """
    k = max(max(lo.bit_length(), hi.bit_length(), (-lo - 1).bit_length() if lo < 0 else 0)
            for lo, hi in (a, b))
    top = (1 << k) - 1
    if a[0] >= 0 and b[0] >= 0:
        if op == "&":
            return (0, min(a[1], b[1]))
        return (0, top)
    return (-(1 << k), top)
