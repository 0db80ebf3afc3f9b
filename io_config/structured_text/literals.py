"""ST literals as Python values: integers in any base, reals, TIME, strings and
characters."""

from __future__ import annotations

from typing import Any

from blark import transform as tf

from function_blocks.st_runtime.conversions import f32
from io_config.structured_text.grammar_nodes import TypedCharacterLiteral
from io_config.structured_text.types import ANY_INT, ANY_REAL, BOOL, REAL, TIME, Elementary

_STRING_ESCAPES = {"$": "$", "'": "'", '"': '"', "L": "\n", "N": "\n", "P": "\f",
                   "R": "\r", "T": "\t"}


#: The base of each based literal node; ``BYTE#16#11`` is a HexBitString, not an Integer.
_BASES: dict[type, int] = {
    tf.BinaryInteger: 2, tf.OctalInteger: 8, tf.HexInteger: 16,
    tf.BinaryBitString: 2, tf.OctalBitString: 8, tf.HexBitString: 16,
}


def literal(node: Any) -> tuple[Any, Elementary] | None:
    """(value, type) of a literal node, None when the node is not a literal.

    Raises
    ------
    ValueError
        For a literal whose text does not make a value.
    """
    if isinstance(node, tf.Boolean):
        return str(node.value).upper() in ("TRUE", "1"), BOOL
    if isinstance(node, (tf.BinaryInteger, tf.OctalInteger, tf.HexInteger, tf.Integer,
                         tf.BitString)):
        base = _BASES.get(type(node), 10)
        text = str(node.value).replace("_", "")
        if base == 10 and "#" in text:
            b, _, text = text.partition("#")
            base = int(b)
        value = int(text, base)
        tname = getattr(node, "type_name", None)
        if tname is not None and str(tname).upper() == "BOOL":
            return bool(value), BOOL
        return value, Elementary(str(tname).upper()) if tname else ANY_INT
    if isinstance(node, tf.Real):
        tname = getattr(node, "type_name", None)
        real = float(str(node.value).replace("_", ""))
        if tname is not None and str(tname).upper() == "REAL":
            return f32(real), REAL  # a REAL# literal is the nearest float32
        return real, (Elementary(str(tname).upper()) if tname else ANY_REAL)
    if isinstance(node, tf.Lduration):  # LTIME#: an LTIME (its integer view counts ns)
        return duration_s(node), Elementary("LTIME")
    if isinstance(node, tf.Duration):
        return duration_s(node), TIME
    if isinstance(node, TypedCharacterLiteral):
        text = unescape(str(node.value))
        if node.type_name in ("CHAR", "WCHAR"):
            if len(text) != 1:
                raise ValueError(f"{node.type_name}# needs one character, found {len(text)}")
            return text, Elementary(node.type_name)
        return text, Elementary(node.type_name, len(text))
    if isinstance(node, tf.String):
        text = unescape(str(node.value))
        # Its own length, so that storing it in a shorter STRING truncates it; "..." is a
        # double-byte string (IEC 61131-3 table 6).
        kind = "WSTRING" if str(node.value).startswith('"') else "STRING"
        return text, Elementary(kind, len(text))
    if isinstance(node, tf.DateTime):
        day = _date_s(node.date)
        return day + _tod_ms(node.time) // 1000, Elementary("DT")
    if isinstance(node, tf.Date):
        return _date_s(node), Elementary("DATE")
    if isinstance(node, tf.TimeOfDay):
        return _tod_ms(node), Elementary("TOD")
    return None


def _date_s(node: Any) -> int:
    """Seconds from 1970-01-01 to a ``D#yyyy-mm-dd`` literal."""
    import datetime as _dt
    day = _dt.date(int(str(node.year)), int(str(node.month)), int(str(node.day or 1)))
    return (day - _dt.date(1970, 1, 1)).days * 86400


def _tod_ms(node: Any) -> int:
    """Milliseconds from midnight to a ``TOD#hh:mm:ss.fff`` literal."""
    seconds = float(str(node.second)) if node.second is not None else 0.0
    return round((int(str(node.hour)) * 3600 + int(str(node.minute)) * 60 + seconds) * 1000)


def duration_s(node: Any) -> float:
    """Seconds of a ``T#...`` literal (``T#1s500ms`` = 1.5, ``T#-2m`` = -120.0), summed
    exactly and rounded once to the nanosecond grid of TIME."""
    from fractions import Fraction
    total = Fraction(0)
    for attr, scale in (("days", 86400), ("hours", 3600), ("minutes", 60),
                        ("seconds", 1), ("milliseconds", Fraction(1, 10**3)),
                        ("microseconds", Fraction(1, 10**6)),
                        ("nanoseconds", Fraction(1, 10**9))):
        part = getattr(node, attr, None)
        if part is not None:
            total += Fraction(str(part).replace("_", "")) * scale
    ns = round(total * 10**9)
    return (-ns if node.negative else ns) / 10**9


def unescape(quoted: str) -> str:
    """The text of a ``'...'`` or ``"..."`` literal with its ``$`` escapes resolved: a
    character code is two hex digits in ``'...'`` (``$0A``), four in ``"..."``."""
    body = quoted[1:-1]
    digits = 4 if quoted.startswith('"') else 2
    out: list[str] = []
    i = 0
    while i < len(body):
        c = body[i]
        if c == "$" and i + 1 < len(body):
            nxt = body[i + 1]
            if nxt.upper() in _STRING_ESCAPES:
                out.append(_STRING_ESCAPES[nxt.upper()])
                i += 2
                continue
            hexpart = body[i + 1: i + 1 + digits]
            try:
                out.append(chr(int(hexpart, 16)))
                i += 1 + digits
                continue
            except ValueError:
                pass
        out.append(c)
        i += 1
    return "".join(out)
