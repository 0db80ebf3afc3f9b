"""ST text of TwinCAT 3 project files (``.TcPOU``, ``.TcDUT``, ``.TcGVL``).

TwinCAT keeps a POU's declaration and its body in separate XML elements and writes no
``END_FUNCTION_BLOCK``; this joins them into the plain ST that the compiler reads,
keeping the declaration's line numbers (the body follows it). A block's ``Method``,
``Property`` and ``Action`` children follow it, as ``METHOD ... END_METHOD``,
``PROPERTY ... GET ... END_GET SET ... END_SET END_PROPERTY`` and ``ACTION name: ...
END_ACTION`` (they belong to the block before them).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from io_config.structured_text.source import mask_comments

_ENDS = {"FUNCTION_BLOCK": "END_FUNCTION_BLOCK", "FUNCTION": "END_FUNCTION",
         "PROGRAM": "END_PROGRAM", "INTERFACE": "END_INTERFACE"}


def twincat_to_st(path: str | Path) -> str:
    """The ST text of one TwinCAT file.

    Raises
    ------
    ValueError
        When the file is not TwinCAT XML.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as err:
        raise ValueError(f"{path}: not a TwinCAT XML file: {err}") from None
    parts: list[str] = []
    for element in root:
        decl = element.findtext("Declaration") or ""
        if element.tag in ("DUT", "GVL"):
            parts.append(decl)
            continue
        body = element.findtext("Implementation/ST")
        code = mask_comments(decl)  # a comment before the keyword may name another
        keyword = code.lstrip().split(None, 1)[0].upper() if code.strip() else ""
        first = _first_keyword(code)
        end = _ENDS.get(first, "")
        if not end and keyword:
            end = _ENDS.get(keyword, "")
        parts.append(f"{decl}\n{body or ''}\n{end}\n")
        parts.extend(_child(child) for child in element if child.tag in _CHILD_ENDS)
    return "\n".join(parts)


#: The children of a POU that are POUs of their own, and the keyword that ends each.
_CHILD_ENDS = {"Method": "END_METHOD", "Property": "END_PROPERTY", "Action": "END_ACTION"}


def _child(element: ET.Element) -> str:
    """The ST of a ``Method`` or ``Action`` child (its declaration, its body, its end
    keyword) or a ``Property`` (its declaration, then its ``Get`` and ``Set`` as ``GET ... END_GET``
    and ``SET ... END_SET``)."""
    decl = element.findtext("Declaration") or ""
    if element.tag == "Action":  # no declaration: its name is the element's
        decl = f"ACTION {element.get('Name', '')}:"
    if element.tag == "Property":
        accessors = [f"{part.tag.upper()}\n{part.findtext('Declaration') or ''}\n"
                     f"{part.findtext('Implementation/ST') or ''}\nEND_{part.tag.upper()}"
                     for part in element if part.tag in ("Get", "Set")]
        return "\n".join([decl, *accessors, "END_PROPERTY", ""])
    body = element.findtext("Implementation/ST") or ""
    return f"{decl}\n{body}\n{_CHILD_ENDS[element.tag]}\n"


def _first_keyword(decl: str) -> str:
    """The POU keyword of a declaration (pragmas and comments may come first)."""
    for word in decl.replace("(", " ").split():
        w = word.upper()
        if w in _ENDS:
            return w
    return ""
