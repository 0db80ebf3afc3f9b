"""Host side of Tc2_Utilities' ``FB_FormatString`` (io_config/platform/tc2/format_string.st):
a format string with up to ten ``T_Arg`` arguments made by ``F_DINT``, ``F_STRING``,
``F_LREAL``, ...

Beckhoff Infosys, Tc2_Utilities, "Format specification": ``%[flags][width][.precision]
type``; characters outside a specification are copied, ``%%`` is one percent sign. Types
``b``/``B`` binary, ``o``/``O`` octal, ``u``/``U`` unsigned decimal, ``d``/``i`` signed
decimal, ``x``/``X`` hexadecimal, ``c``/``C`` one byte character (BYTE, USINT), ``f``/``F``,
``e``/``E``, ``g``/``G`` floating point (REAL, LREAL; ``#INF`` / ``-#INF`` for the
infinities), ``s``/``S`` a string. Flags ``-`` (left-justify), ``+`` (sign), ``0``
(zero padding), `` `` (blank for the sign), ``#`` (prefix ``0``/``0x``, or a decimal
point). "Format error codes": 16#10 + n a percent sign where it cannot be, 16#40 + n a
bad width, 16#80 + n a bad precision, 16#800 + n an unsupported type, 16#1000 + n a
type that does not fit the argument, 16#2000 + n no argument left for a
specification, 16#8000 + n the result longer than a T_MaxString (255 characters), n the
argument's number (1..10). Arguments past the last specification are not used. A
negative integer under ``b``, ``o``, ``u``, ``x`` is its two's complement in its type's
width.
"""

from __future__ import annotations

import math
import re
from typing import Any

from function_blocks.st_runtime.pointers import Spec, load
from runtime.function_block import CycleContext

#: ``E_ArgType`` values (io_config/platform/tc2/format_string.st) and how their data
#: is laid out.
_LAYOUTS: dict[int, Spec] = {
    1: ("I", 1, False), 2: ("I", 2, False), 3: ("I", 4, False), 4: ("F", 4),
    5: ("F", 8), 6: ("I", 1, True), 7: ("I", 2, True), 8: ("I", 4, True),
    9: ("I", 1, False), 10: ("I", 2, False), 11: ("I", 4, False), 12: ("S", 255, 1),
    13: ("B",), 19: ("I", 8, False), 20: ("I", 8, False), 21: ("I", 8, True),
}
_BYTE_TYPES = (1, 9)  # BYTE, USINT: the ones %c takes
_STRING = 12
_REALS = (4, 5)
_SPEC = re.compile(r"%([-+0 #]*)(\d*)(?:\.(\d*))?([A-Za-z%]?)")
_MAX_LENGTH = 255


class _FormatError(Exception):
    def __init__(self, code: int) -> None:
        super().__init__(f"format error 16#{code:X}")
        self.code = code


def _argument(arg: Any) -> tuple[int, Any]:
    """(E_ArgType, value) of a ``T_Arg`` struct."""
    kind = int(arg.f_ETYPE)
    layout = _LAYOUTS.get(kind)
    if layout is None:
        return kind, None
    return kind, load(arg.f_PDATA, layout)


def _real_text(value: float, flags: str, width: str, precision: str, kind: str) -> str:
    if math.isinf(value):
        return "#INF" if value > 0 else "-#INF"
    if math.isnan(value):
        return "#NAN"
    return ("%" + flags + width + ("." + precision if precision else "") + kind) % value


def _one(flags: str, width: str, precision: str, kind: str, arg_type: int, value: Any,
         number: int) -> str:
    low = kind.lower()
    if low == "s":
        if arg_type != _STRING:
            raise _FormatError(0x1000 + number)
        text = str(value)
        if precision:
            text = text[:int(precision)]
        return text.ljust(int(width or 0)) if "-" in flags else text.rjust(int(width or 0))
    if low in "feg":
        if arg_type not in _REALS:
            raise _FormatError(0x1000 + number)
        return _real_text(float(value), flags, width, precision, kind if low != "f"
                          else "f")
    if arg_type in _REALS or arg_type == _STRING or value is None:
        raise _FormatError(0x1000 + number)
    n = int(value)
    layout = _LAYOUTS[arg_type]
    if low in "boux" and n < 0 and layout[0] == "I":
        n &= (1 << (8 * int(layout[1]))) - 1
    if low == "c":
        if arg_type not in _BYTE_TYPES:
            raise _FormatError(0x1000 + number)
        return ("%" + flags.replace("0", "") + width + "c") % chr(n & 0xFF)
    if low == "b":
        digits = format(n, "b")
        if precision:
            digits = digits.rjust(int(precision), "0")
        pad = "0" if "0" in flags and "-" not in flags else " "
        w = int(width or 0)
        return digits.ljust(w) if "-" in flags else digits.rjust(w, pad)
    if low in ("u", "d", "i"):
        kind = "d"
    elif low == "o":
        kind = "o"
    code = "%" + flags + width + ("." + precision if precision else "") + kind
    return code % n


def _format(fmt: str, args: tuple[Any, ...]) -> tuple[str, int]:
    """The formatted text and the error code (0: none)."""
    out: list[str] = []
    pos = 0
    number = 0
    try:
        for m in _SPEC.finditer(fmt):
            out.append(fmt[pos:m.start()])
            pos = m.end()
            flags, width, precision, kind = m.groups()
            if kind == "%":
                if flags or width or precision is not None:
                    raise _FormatError(0x10 + number + 1)
                out.append("%")
                continue
            number += 1
            if not kind:
                raise _FormatError(0x10 + number)
            if kind.lower() not in "bocfegxsdiu":
                raise _FormatError(0x800 + number)
            if width and int(width) > _MAX_LENGTH:
                raise _FormatError(0x40 + number)
            if precision and int(precision) > _MAX_LENGTH:
                raise _FormatError(0x80 + number)
            if number > len(args) or int(args[number - 1].f_ETYPE) == 0:
                raise _FormatError(0x2000 + number)
            arg_type, value = _argument(args[number - 1])
            out.append(_one(flags, width, precision or "", kind, arg_type, value, number))
        out.append(fmt[pos:])
    except _FormatError as err:
        return "", err.code
    text = "".join(out)
    if len(text) > _MAX_LENGTH:
        return text[:_MAX_LENGTH], 0x8000 + number
    return text, 0


def format_text(ctx: CycleContext, fmt: str, *args: Any) -> str:
    """``sOut`` of FB_FormatString: ``fmt`` with its specifications replaced by the
    arguments (the empty string on an error)."""
    return _format(fmt, args)[0]


def format_error(ctx: CycleContext, fmt: str, *args: Any) -> int:
    """``nErrId`` of FB_FormatString: 0, or the format error code (see the module)."""
    return _format(fmt, args)[1]
