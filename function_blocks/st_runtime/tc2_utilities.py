"""Host side of the Tc2_Utilities string functions of the ST platform library that are
shorter in Python than in ST (io_config/platform/tc2/string_functions.st)."""

from __future__ import annotations

from runtime.function_block import CycleContext


def _cp1252_table(upper: bool) -> dict[int, str]:
    """The case mapping within Windows code page 1252: a letter whose other case is one
    character of the same code page (``ß`` has no upper case there and stays)."""
    table: dict[int, str] = {}
    for byte in range(256):
        try:
            ch = bytes([byte]).decode("cp1252")
        except UnicodeDecodeError:
            continue
        other = ch.upper() if upper else ch.lower()
        if other != ch and len(other) == 1:
            try:
                other.encode("cp1252")
            except UnicodeEncodeError:
                continue
            table[ord(ch)] = other
    return table


_LOWER = _cp1252_table(upper=False)
_UPPER = _cp1252_table(upper=True)


def to_lower(ctx: CycleContext, text: str) -> str:
    """``F_ToLCase(in)``: the upper-case letters of the string in lower case, within
    Windows code page 1252 (Tc2_Utilities' default character set).

    Infosys, Tc2_Utilities, F_ToLCase (https://infosys.beckhoff.com/content/1033/
    tcplclib_tc2_utilities/35131403.html). ``GLOBAL_SBCS_TABLE`` (code page 1250) is not
    provided.
    """
    return text.translate(_LOWER)


def to_upper(ctx: CycleContext, text: str) -> str:
    """``F_ToUCase(in)``: the lower-case letters in upper case, within code page 1252
    (Infosys, Tc2_Utilities, F_ToUCase)."""
    return text.translate(_UPPER)


def hex_string(ctx: CycleContext, value: int, precision: int, lo_case: bool) -> str:
    """``BYTE_TO_HEXSTR``, ``WORD_TO_HEXSTR``, ``DWORD_TO_HEXSTR``, ``LWORD_TO_HEXSTR``:
    ``value`` in base 16, left-padded with zeros to ``precision`` digits (never cut);
    0 at precision 0 is the empty string.

    Infosys, Tc2_Utilities, DWORD_TO_HEXSTR (https://infosys.beckhoff.com/content/1033/
    tcplclib_tc2_utilities/35088395.html): 43981 at precision 1 gives 'ABCD' ('abcd'
    with bLoCase), 15 at 4 gives '000F', 0 at 0 gives ''.
    """
    if value == 0 and precision <= 0:
        return ""
    digits = format(int(value), "x" if lo_case else "X")
    return digits.rjust(max(int(precision), 0), "0")
