"""Generic inputs ``ANY``, ``ANY_NUM``, ``ANY_INT``, ... of a FUNCTION or METHOD, as
TwinCAT has them: inside, the input is a ``__SYSTEM.AnyType`` structure with
``TypeClass`` (a ``__SYSTEM.TYPE_CLASS``), ``pValue`` (a ``POINTER TO BYTE`` to the
argument) and ``diSize`` (its ``SIZEOF``).

The caller builds the structure: a variable is passed by its address (what the function
writes through ``pValue`` changes it), any other expression by the address of a copy.
An untyped integer literal is a DINT (LINT beyond), an untyped real an LREAL.
"""

from __future__ import annotations

from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text.pointer_code import address_of, spec_code
from io_config.structured_text.pointer_layout import sizeof
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import Library
from io_config.structured_text.typed_expr import Expr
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

#: ``__SYSTEM.TYPE_CLASS``, in TwinCAT's order (a UDINT enumeration).
TYPE_CLASSES = (
    "TYPE_BOOL", "TYPE_BIT", "TYPE_BYTE", "TYPE_WORD", "TYPE_DWORD", "TYPE_LWORD",
    "TYPE_SINT", "TYPE_INT", "TYPE_DINT", "TYPE_LINT", "TYPE_USINT", "TYPE_UINT",
    "TYPE_UDINT", "TYPE_ULINT", "TYPE_REAL", "TYPE_LREAL", "TYPE_STRING", "TYPE_WSTRING",
    "TYPE_TIME", "TYPE_DATE", "TYPE_DATEANDTIME", "TYPE_TIMEOFDAY", "TYPE_POINTER",
    "TYPE_REFERENCE", "TYPE_SUBRANGE", "TYPE_ENUM", "TYPE_ARRAY", "TYPE_PARAMS",
    "TYPE_USERDEF", "TYPE_NONE", "TYPE_ANY", "TYPE_ANYBIT", "TYPE_ANYDATE", "TYPE_ANYINT",
    "TYPE_ANYNUM", "TYPE_ANYREAL", "TYPE_LAZY", "TYPE_LTIME", "TYPE_BITCONST",
    "TYPE_INTERFACE",
)
_CLASS_OF = {"DT": "TYPE_DATEANDTIME", "TOD": "TYPE_TIMEOFDAY", "DATE": "TYPE_DATE"}

#: The generic type names a declaration may use, and which arguments each takes.
GENERICS = ("ANY", "ANY_NUM", "ANY_INT", "ANY_REAL", "ANY_BIT", "ANY_STRING", "ANY_DATE",
            "ANY_ELEMENTARY", "ANY_MAGNITUDE", "ANY_SIGNED", "ANY_UNSIGNED", "ANY_DERIVED")

ANY_TYPE_KEY = "__SYSTEM.ANYTYPE"
TYPE_CLASS_KEY = "__SYSTEM.TYPE_CLASS"
#: CODESYS's Base Interfaces library names the same enumeration ``IBaseLibrary.TypeClass``
#: (TcUnit declares its fields with it and compares them with an ANY's ``TypeClass``).
BASE_LIBRARY_TYPE_CLASS_KEY = "IBASELIBRARY.TYPECLASS"
#: The system namespaces whose types are named ``Namespace.Type`` (upper case).
SYSTEM_NAMESPACES = ("__SYSTEM", "IBASELIBRARY")


class AnyCompiler(Protocol):
    """What a generic argument needs of the expression compiler."""

    ctx: PouContext
    raw_references: bool

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def rvalue(self, node: Any) -> Expr: ...

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str: ...


def register(lib: Library) -> None:
    """Put ``__SYSTEM.TYPE_CLASS`` and ``__SYSTEM.AnyType`` in the library's types
    (names no ST declaration can take)."""
    if ANY_TYPE_KEY in lib.types:
        return
    classes = EnumType("__SYSTEM.TYPE_CLASS", {k: i for i, k in enumerate(TYPE_CLASSES)},
                       base=Elementary("UDINT"), qualified_only=True)
    lib.types[TYPE_CLASS_KEY] = classes
    lib.types[BASE_LIBRARY_TYPE_CLASS_KEY] = classes
    lib.types[ANY_TYPE_KEY] = StructType("__SYSTEM.AnyType", {
        "TYPECLASS": ("TypeClass", classes, None),
        "PVALUE": ("pValue", PointerType(Elementary("BYTE")), None),
        "DISIZE": ("diSize", Elementary("DINT"), None),
    }, py_name="_st___SYSTEM_ANYTYPE")


def generic_type(lib: Library, name: str) -> StructType | None:
    """The input type of a generic name (``ANY_NUM``): an AnyType marked with it."""
    key = name.upper()
    if key not in GENERICS:
        return None
    register(lib)
    base = lib.types[ANY_TYPE_KEY]
    assert isinstance(base, StructType)
    return StructType(key, base.fields, py_name=base.py_name, generic=key)


def _accepts(generic: str, t: StType) -> bool:
    if generic in ("ANY", "ANY_DERIVED"):
        return not isinstance(t, (FbType, InterfaceType))
    if isinstance(t, EnumType):
        t = t.base
    if not isinstance(t, Elementary):
        return False
    if generic == "ANY_ELEMENTARY":
        return True
    if generic in ("ANY_NUM", "ANY_MAGNITUDE"):
        return t.is_numeric or (generic == "ANY_MAGNITUDE" and t.is_time)
    if generic == "ANY_INT":
        return t.is_int and t.name not in ("BYTE", "WORD", "DWORD", "LWORD")
    if generic == "ANY_SIGNED":
        return t.is_int and t.signed and t.name not in ("BYTE", "WORD", "DWORD", "LWORD")
    if generic == "ANY_UNSIGNED":
        return t.is_int and not t.signed
    if generic == "ANY_REAL":
        return t.is_real
    if generic == "ANY_BIT":
        return t.is_bool or t.name in ("BYTE", "WORD", "DWORD", "LWORD")
    if generic == "ANY_STRING":
        return t.is_string
    if generic == "ANY_DATE":
        return t.name in ("DATE", "DT", "TOD")
    return False


def _type_class(t: StType) -> str:
    if isinstance(t, EnumType):
        return "TYPE_ENUM"
    if isinstance(t, ArrayType):
        return "TYPE_ARRAY"
    if isinstance(t, StructType):
        return "TYPE_USERDEF"
    if isinstance(t, PointerType):
        return "TYPE_REFERENCE" if t.reference else "TYPE_POINTER"
    assert isinstance(t, Elementary)
    if t.subrange is not None:
        return "TYPE_SUBRANGE"
    return _CLASS_OF.get(t.name, f"TYPE_{t.name}")


def any_argument(exprs: AnyCompiler, node: Any, param: StructType, name: str) -> str:
    """The ``__SYSTEM.AnyType`` of an argument of the generic input ``name``."""
    ctx = exprs.ctx
    e = exprs.rvalue(node)
    t: StType = e.type
    if isinstance(t, Elementary) and t.name in ("ANY_INT", "ANY_REAL"):
        if t.name == "ANY_REAL":
            t = Elementary("LREAL")
        else:
            t = Elementary("DINT" if -2**31 <= int(e.const or 0) < 2**31 else "LINT")
    elif isinstance(t, Elementary) and t.is_string and not t.length:
        t = Elementary(t.name, max(len(str(e.const or "")), 1) if e.const is not None
                       else 255)
    if not _accepts(param.generic, t):
        raise ctx.error(f"type mismatch in argument {name}: {param.generic} does not take "
                        f"{t}", node)
    try:
        spec = spec_code(t)
        size = sizeof(t)
    except ValueError as err:
        raise ctx.error(str(err), node) from None
    classes = ctx.library.types[TYPE_CLASS_KEY]
    assert isinstance(classes, EnumType)
    cls = classes.values[_type_class(t)]
    located = isinstance(node, (tf.SimpleVariable, tf.MultiElementVariable)) and (
        e.const is None)
    if located:
        ptr = address_of(exprs, node).code
    else:
        value = exprs.convert(e, t, node, f"argument {name}")
        ptr = f"_rt_adr([{value}], 0, 0, {spec})"  # a copy: an expression has no place
    return f"{param.py_name}.make(f_TYPECLASS={cls}, f_PVALUE={ptr}, f_DISIZE={size})"
