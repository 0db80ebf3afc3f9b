"""CHAR, WCHAR, STRING and WSTRING in the compiler: where a string constant fits, and
the conversions between the character types and to and from the integers.

STRING and CHAR hold single-byte characters (codes 0..255), WSTRING and WCHAR
double-byte ones (0..65535); the four are distinct types, converted explicitly
(``STRING_TO_WSTRING``, ``CHAR_TO_BYTE``, ...). A string literal is the exception, as an
untyped integer literal is for the integers: one that fits is taken as any of them
(``c : CHAR := 'a'``, ``ws : WSTRING := 'abc'``, ``IF c = 'a'``).
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text.conversion_code import convert_code
from io_config.structured_text.types import Elementary, StType

#: Bits of a character's code in each character type.
CODE_BITS = {"STRING": 8, "CHAR": 8, "WSTRING": 16, "WCHAR": 16}
#: The integer type of the code of a character (CHAR_TO_BYTE, WCHAR_TO_WORD).
_CODE_TYPES = {8: Elementary("BYTE"), 16: Elementary("WORD")}


def constant_as(const: Any, src: StType, dst: StType) -> str | None:
    """The value a string constant of type ``src`` takes where a ``dst`` is expected,
    when ``dst`` is another character type the constant fits (every code within its
    width, one character for CHAR and WCHAR); None otherwise."""
    if not (isinstance(const, str) and isinstance(src, Elementary) and src.is_string
            and isinstance(dst, Elementary) and dst.name in CODE_BITS
            and dst.name != src.name):
        return None
    if any(ord(c) >> CODE_BITS[dst.name] for c in const):
        return None
    if dst.is_char:
        return const if len(const) == 1 else None
    return const[: dst.length] if dst.length else const


def involved(src: Elementary, dst: Elementary) -> bool:
    """A conversion :func:`conversion_code` makes: from or to CHAR or WCHAR, or between
    STRING and WSTRING."""
    return src.is_char or dst.is_char or (src.is_string and dst.is_string
                                          and src.name != dst.name)


def conversion_code(code: str, src: Elementary, dst: Elementary
                    ) -> tuple[str, Elementary] | None:
    """(code, type) of ``SRC_TO_DST`` of the value ``code``, None when the standard has
    no such conversion (CHAR to REAL, ...)."""
    if src.is_char and dst.is_int:
        # The character's code, an unsigned integer, narrowed to the integer type.
        code_t = _CODE_TYPES[CODE_BITS[src.name]]
        return convert_code(f"ord({code})", code_t, dst), dst
    if src.is_int and dst.is_char:
        return f"_rt_code_to_char({code}, {CODE_BITS[dst.name]})", dst
    if not (src.name in CODE_BITS and dst.name in CODE_BITS):
        return None
    narrowing = CODE_BITS[src.name] > CODE_BITS[dst.name]
    if dst.is_char and not src.is_char:
        code = f"_rt_first_char({code})"
    if narrowing:
        code = f"_rt_to_single_byte({code})"
    # A string result has no declared length: storing it truncates it.
    return code, Elementary(dst.name)
