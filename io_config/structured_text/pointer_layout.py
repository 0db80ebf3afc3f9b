"""The byte layout of an ST type, as the pointer run time
(:mod:`function_blocks.st_runtime.pointers`) takes it, and ``SIZEOF``.

Sizes are TwinCAT 3's on x64: BOOL, SINT, USINT, BYTE, CHAR 1; INT, UINT, WORD, WCHAR 2;
DINT, UDINT, DWORD, REAL, TIME (ms), DATE, DT, TOD 4; LINT, ULINT, LWORD, LREAL, LTIME
(ns) 8; STRING[n] n + 1, WSTRING[n] 2 (n + 1); a pointer or reference 8; an
enumeration its base type's; an array its elements'; a struct its fields each aligned
to its size (at most 8, a string to 1, at most n with ``{attribute 'pack_mode' :=
'n'}``) and padded to its largest alignment; a UNION its largest member's, padded
likewise.
"""

from __future__ import annotations

from function_blocks.st_runtime.integers import INT_TYPES
from function_blocks.st_runtime.pointers import Spec, align_of, size_of
from io_config.structured_text.symbols import py_field
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    InterfaceType,
    PointerType,
    StructType,
    StType,
)

_CALENDAR = {"DATE": 4, "DT": 4, "TOD": 4}


def layout(t: StType) -> Spec:
    """The layout specification of ``t``."""
    if isinstance(t, EnumType):
        return layout(t.base)
    if isinstance(t, (PointerType, InterfaceType)):
        return ("P",)
    if isinstance(t, FbType):
        return ("O", t.name)
    if isinstance(t, ArrayType):
        if t.open:
            raise ValueError(f"no byte layout for {t}: its bounds are known at run time")
        spec = layout(t.elem)
        for lo, hi in reversed(t.bounds):
            spec = ("A", spec, hi - lo + 1)
        return spec
    if isinstance(t, StructType) and t.union:
        members = [layout(ft) for _, ft, _ in t.fields.values()]
        align = max((align_of(m) for m in members), default=1)
        size = max((size_of(m) for m in members), default=0)
        return ("U", t.name, (size + align - 1) // align * align, align)
    if isinstance(t, StructType):
        fields = tuple((py_field(k), layout(ft)) for k, (_, ft, _) in t.fields.items())
        return ("R", t.name, fields, t.pack) if t.pack else ("R", t.name, fields)
    name = t.name
    if name == "BOOL":
        return ("B",)
    if name in _CALENDAR:
        return ("I", 4, False)
    if name in INT_TYPES:
        bits, signed = INT_TYPES[name]
        return ("I", bits // 8, signed)
    if name == "REAL":
        return ("F", 4)
    if name == "LREAL":
        return ("F", 8)
    if name == "TIME":
        return ("T", 4)
    if name == "LTIME":
        return ("T", 8)
    if name in ("CHAR", "WCHAR"):
        return ("C", 1 if name == "CHAR" else 2)
    if isinstance(t, Elementary) and t.is_string:
        return ("S", t.length or 80, 1 if name == "STRING" else 2)
    raise ValueError(f"no byte layout for {t}")


def sizeof(t: StType) -> int:
    """``SIZEOF`` of a value of type ``t`` in bytes."""
    return size_of(layout(t))
