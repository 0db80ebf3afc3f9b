"""Conversions between the character types: STRING and CHAR hold single-byte characters
(codes 0..255, Latin-1), WSTRING and WCHAR double-byte ones (UCS-2, 0..65535); a CHAR is
a Python string of one character."""

from __future__ import annotations

#: What a character a single byte cannot hold becomes (as TwinCAT's conversion does).
UNREPRESENTABLE = "?"


def to_single_byte(text: str) -> str:
    """``WSTRING_TO_STRING``, ``WCHAR_TO_CHAR``: each character above 255 is replaced by
    ``'?'``."""
    if all(c <= "\xff" for c in text):
        return text
    return "".join(c if c <= "\xff" else UNREPRESENTABLE for c in text)


def first_character(text: str) -> str:
    """``STRING_TO_CHAR``, ``WSTRING_TO_WCHAR``: the first character, ``$00`` for an
    empty string."""
    return text[:1] or "\x00"


def code_to_character(code: int, bits: int) -> str:
    """``BYTE_TO_CHAR``, ``WORD_TO_WCHAR``: the character of the low ``bits`` of
    ``code``."""
    return chr(code & ((1 << bits) - 1))
