"""TIME, LTIME and the calendar types of the reference, as TwinCAT 3 holds them
(Beckhoff Infosys, "TIME, LTIME" and "DATE, DATE_AND_TIME, TIME_OF_DAY"):

* ``TIME`` is a 32-bit unsigned count of milliseconds, ``LTIME`` a 64-bit unsigned count
  of nanoseconds, ``TOD`` milliseconds since midnight (32 bits), ``DATE`` and ``DT``
  seconds since 1970-01-01 00:00 (32 bits; a DATE is a midnight).
* ``T#1d2h3m4s5ms`` (``TIME#``), ``LTIME#...`` (also ``us`` and ``ns``),
  ``TOD#12:30:15.5``, ``D#2020-01-02``, ``DT#2020-01-02-03:04:05``: any units in
  order, each once, underscores between them allowed.
* ``TIME_TO_DINT(t)`` (and every integer type) is the count (ms, ns, s) narrowed;
  ``DINT_TO_TIME(n)`` the reverse. ``DT_TO_DATE`` is the midnight of its day,
  ``DT_TO_TOD`` the milliseconds since it; ``TIME_TO_LTIME`` multiplies by 10**6,
  ``LTIME_TO_TIME`` divides.

Where TwinCAT and the project's documented rule part (the README: TIME is held in
seconds on the nanosecond grid, so a negative TIME, one past 2**32 ms, or a division
that leaves milliseconds with a remainder are not TwinCAT's wrapped or truncated
values), the reference raises :class:`Undefined`: such a program is not compared.
"""

from __future__ import annotations

import calendar
import re

#: The types of this module and the unit of their counts, in nanoseconds.
TIME_TYPES = {"TIME": 10**6, "LTIME": 1, "TOD": 10**6, "DATE": 10**9, "DT": 10**9}
#: Their width: the counts are unsigned.
TIME_BITS = {"TIME": 32, "LTIME": 64, "TOD": 32, "DATE": 32, "DT": 32}
_PREFIXES = {"T": "TIME", "TIME": "TIME", "LTIME": "LTIME", "LT": "LTIME",
             "TOD": "TOD", "TIME_OF_DAY": "TOD", "D": "DATE", "DATE": "DATE",
             "DT": "DT", "DATE_AND_TIME": "DT"}
_UNIT_NS = {"d": 86_400 * 10**9, "h": 3_600 * 10**9, "m": 60 * 10**9, "s": 10**9,
            "ms": 10**6, "us": 10**3, "ns": 1}
_COMPONENT = re.compile(r"(\d+)(ms|us|ns|d|h|m|s)_?")
DAY_MS = 86_400_000


class Undefined(Exception):
    """A TIME value where TwinCAT and the project's documented rule part."""


def time_prefix(head: str) -> str | None:
    """The type of a literal ``head#...`` when ``head`` names a time or calendar type."""
    return _PREFIXES.get(head.upper())


def time_literal(t: str, body: str) -> int:
    """The count of the literal ``t#body`` in ``t``'s unit."""
    if t in ("TIME", "LTIME"):
        text = body.lower()
        total, at = 0, 0
        while at < len(text):
            match = _COMPONENT.match(text, at)
            if match is None:
                raise ValueError(f"internal: bad duration {body!r}")
            total += int(match.group(1)) * _UNIT_NS[match.group(2)]
            at = match.end()
        return checked(total // TIME_TYPES[t], t, exact=total % TIME_TYPES[t] == 0)
    if t == "TOD":
        return _clock_ms(body)
    if t == "DATE":
        y, mo, d = (int(x) for x in body.split("-"))
        return calendar.timegm((y, mo, d, 0, 0, 0))
    day, _, clock = body.rpartition("-")
    return time_literal("DATE", day) + _clock_ms(clock) // 1000


def _clock_ms(text: str) -> int:
    h, m, s = text.split(":")
    whole, _, frac = s.partition(".")
    ms = int((frac + "000")[:3]) if frac else 0
    return ((int(h) * 60 + int(m)) * 60 + int(whole)) * 1000 + ms


def checked(count: int, t: str, exact: bool = True) -> int:
    """``count`` as a value of ``t``, or :class:`Undefined` outside ``0 .. 2**bits - 1``
    (TwinCAT wraps, the project does not) or when a division was not exact."""
    if not exact or not 0 <= count < 1 << TIME_BITS[t]:
        raise Undefined(f"{t} count {count}{'' if exact else ' (inexact)'}")
    return count


def time_conversion(value: int, src: str, dst: str) -> int:
    """``SRC_TO_DST`` between two of the time and calendar types."""
    if src == dst:
        return value
    if (src, dst) == ("DT", "DATE"):
        return value - value % 86_400
    if (src, dst) == ("DT", "TOD"):
        return value % 86_400 * 1000
    if (src, dst) == ("DATE", "DT"):
        return value
    ns = value * TIME_TYPES[src]
    return checked(ns // TIME_TYPES[dst], dst, exact=ns % TIME_TYPES[dst] == 0)


def time_binary(op: str, ta: str, a: int, tb: str, b: int) -> tuple[str, int]:
    """Type and value of ``a op b`` where one side is a time or calendar type
    (IEC 61131-3 table 30, TwinCAT's ``ADD_TIME`` ... with the operators): TIME and
    LTIME add and subtract their own kind and are multiplied and divided by an integer;
    ``TOD/DT +- TIME`` moves the clock, ``TOD - TOD``, ``DATE - DATE``, ``DT - DT`` is a
    TIME."""
    if op in ("+", "-") and ta == tb and ta in ("TIME", "LTIME"):
        return ta, checked(a + b if op == "+" else a - b, ta)
    if op in ("+", "-") and ta in ("TOD", "DT") and tb == "TIME":
        shift = b if ta == "TOD" else _whole(b, 1000)
        count = a + shift if op == "+" else a - shift
        if ta == "TOD" and not 0 <= count < DAY_MS:
            raise Undefined("TOD past midnight")
        return ta, checked(count, ta)
    if op == "-" and ta == tb and ta in ("TOD", "DATE", "DT"):
        return "TIME", checked((a - b) * (1 if ta == "TOD" else 1000), "TIME")
    if op == "*":
        return ta, checked(a * b, ta)
    if op == "/":
        if b == 0:
            raise ZeroDivisionError
        q = abs(a) // abs(b) * (1 if (a >= 0) == (b >= 0) else -1)
        return ta, checked(q, ta, exact=q * b == a)
    raise TypeError(f"internal: no time operation {ta} {op} {tb}")


def _whole(count: int, unit: int) -> int:
    if count % unit:
        raise Undefined("a DT moved by a TIME with milliseconds")
    return count // unit
