"""IEC numeric and selection standard functions that need more than one Python operator."""

from __future__ import annotations

import math
from typing import TypeVar

T = TypeVar("T")


def limit(mn: T, value: T, mx: T) -> T:
    """``LIMIT(MN, IN, MX)``: ``IN`` clamped to ``[MN, MX]``, as the standard defines it,
    ``MAX(MN, MIN(IN, MX))`` (so ``MN`` wins when ``MN > MX``)."""
    if value > mx:  # type: ignore[operator]
        value = mx
    if value < mn:  # type: ignore[operator]
        return mn
    return value


def sel(g: bool, in0: T, in1: T) -> T:
    """``SEL(G, IN0, IN1)``: ``IN1`` when ``G`` else ``IN0``."""
    return in1 if g else in0


def mux(k: int, *inputs: T) -> T:
    """``MUX(K, IN0, ...)``: input number ``K``.

    Raises
    ------
    IndexError
        When ``K`` selects no input.
    """
    if not 0 <= k < len(inputs):
        raise IndexError(f"MUX selector {k} outside 0..{len(inputs) - 1}")
    return inputs[k]


def ln(x: float) -> float:
    """Natural logarithm; NaN below 0 and -inf at 0 as a PLC's FPU gives them."""
    if x > 0.0:
        return math.log(x)
    return -math.inf if x == 0.0 else math.nan


def log10(x: float) -> float:
    """Base-10 logarithm with :func:`ln`'s edge values."""
    if x > 0.0:
        return math.log10(x)
    return -math.inf if x == 0.0 else math.nan


def sqrt(x: float) -> float:
    """Square root; NaN below 0 (no exception, as on a PLC)."""
    return math.sqrt(x) if x >= 0.0 else math.nan


def expt(base: float, exponent: float) -> float:
    """``EXPT`` and ``**``: ``base ** exponent`` as a double, with IEEE 754's values where
    it is not finite: an overflow or a negative power of 0 is infinite, negative when
    ``base`` is negative (or -0.0) and ``exponent`` an odd integer; a negative ``base``
    with a non-integer ``exponent`` gives NaN."""
    x, y = float(base), float(exponent)
    try:
        return math.pow(x, y)
    except OverflowError:
        return -math.inf if x < 0 and _odd(y) else math.inf
    except ValueError:  # 0 to a negative power, or a negative base to a fraction
        if x == 0.0:
            return math.copysign(math.inf, x) if _odd(y) else math.inf
        return math.nan


def _odd(y: float) -> bool:
    return y.is_integer() and y % 2 == 1


def asin(x: float) -> float:
    """Arc sine; NaN outside [-1, 1]."""
    return math.asin(x) if -1.0 <= x <= 1.0 else math.nan


def acos(x: float) -> float:
    """Arc cosine; NaN outside [-1, 1]."""
    return math.acos(x) if -1.0 <= x <= 1.0 else math.nan


def exp(x: float) -> float:
    """Exponential; +inf on overflow."""
    try:
        return math.exp(x)
    except OverflowError:
        return math.inf
