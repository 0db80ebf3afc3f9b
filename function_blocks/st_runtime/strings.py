"""IEC string standard functions. Positions are 1-based as in the standard; out of
range arguments give the empty string (or 0 for FIND) rather than an exception."""

from __future__ import annotations


def left(s: str, n: int) -> str:
    """``LEFT(IN, L)``: the first ``L`` characters."""
    return s[: max(n, 0)]


def right(s: str, n: int) -> str:
    """``RIGHT(IN, L)``: the last ``L`` characters."""
    return s[len(s) - n:] if 0 < n <= len(s) else (s if n > len(s) else "")


def mid(s: str, n: int, p: int) -> str:
    """``MID(IN, L, P)``: ``L`` characters from position ``P`` (1-based)."""
    if p < 1 or n <= 0:
        return ""
    return s[p - 1: p - 1 + n]


def find(s: str, pattern: str) -> int:
    """``FIND(IN1, IN2)``: 1-based position of ``IN2`` in ``IN1``, 0 when absent."""
    return s.find(pattern) + 1 if pattern else 0


def insert(s: str, t: str, p: int) -> str:
    """``INSERT(IN1, IN2, P)``: ``IN2`` inserted after character ``P`` of ``IN1``."""
    p = min(max(p, 0), len(s))
    return s[:p] + t + s[p:]


def delete(s: str, n: int, p: int) -> str:
    """``DELETE(IN, L, P)``: ``L`` characters removed from position ``P`` (1-based)."""
    if p < 1 or n <= 0:
        return s
    return s[: p - 1] + s[p - 1 + n:]


def replace(s: str, t: str, n: int, p: int) -> str:
    """``REPLACE(IN1, IN2, L, P)``: ``L`` characters from ``P`` replaced by ``IN2``."""
    if p < 1:
        return s
    return s[: p - 1] + t + s[p - 1 + max(n, 0):]


def fit(s: str, length: int) -> str:
    """A value stored in a ``STRING(length)`` variable: longer text is cut."""
    return s if len(s) <= length else s[:length]
