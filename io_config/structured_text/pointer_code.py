"""Code of pointers and references: ``ADR``, ``REF=``, ``^``, pointer arithmetic and
comparison, ``SIZEOF``, ``__ISVALIDREF``, ``MEMCPY``/``MEMSET``/``MEMCMP``.

A pointer is a handle of :mod:`function_blocks.st_runtime.pointers` (or 0): ``ADR(x)``
names where ``x`` is held (a container and key, the object of an array or struct, or a
:class:`~function_blocks.st_runtime.pointers.Cell` of a Python local, which
:func:`cell_lines` defines at the start of the generated function). Dereferencing gives
the type its layout; the run time checks every access against what the pointer was
taken from.
"""

from __future__ import annotations

import re
from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text.pointer_layout import layout, sizeof
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import (
    BOOL,
    DEFAULT_STRING_LENGTH,
    ELEMENTARY_NAMES,
    TYPE_ALIASES,
    ArrayType,
    Elementary,
    FbType,
    InterfaceType,
    PointerType,
    StructType,
    StType,
)

RUNTIME_IMPORTS = """\
from function_blocks.st_runtime.pointers import (
    Cell as _rt_Cell, address as _rt_adr, load as _rt_load, store as _rt_store,
    view as _rt_view, aggregate as _rt_aggregate, offset as _rt_ptr_offset,
    difference as _rt_ptr_diff, is_valid as _rt_isvalidref, memcpy as _rt_memcpy,
    memset as _rt_memset, memcmp as _rt_memcmp)
"""

_BYTE = Elementary("BYTE")
_ATTR = re.compile(r"^(.*)\.(f_\w+)$")
_POINTER_CALLS = frozenset({"ADR", "SIZEOF", "XSIZEOF", "__ISVALIDREF", "MEMCPY", "MEMSET",
                            "MEMCMP"})


class PointerCompiler(Protocol):
    """What pointer code needs of the expression compiler."""

    ctx: PouContext
    raw_references: bool

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def rvalue(self, node: Any) -> Expr: ...

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str: ...


def uses_addresses(body: Any) -> bool:
    """Whether ``body`` takes an address (``ADR``, ``REF=``): then a block keeps its
    variables in its instance, so that a pointer stays valid between cycles."""
    found = False

    def visit(node: Any) -> None:
        nonlocal found
        if found or node is None or isinstance(node, (str, int, float, bool)):
            return
        if isinstance(node, list):
            for item in node:
                visit(item)
            return
        if isinstance(node, tf.ReferenceAssignmentStatement) or (
                isinstance(node, tf.FunctionCall) and isinstance(node.name, tf.SimpleVariable)
                and str(node.name.name).upper() == "ADR"):
            found = True
            return
        fields = getattr(node, "__dataclass_fields__", None)
        if fields:
            for name in fields:
                if name != "meta":
                    visit(getattr(node, name))

    visit(body)
    return found


def wrap_indirection(t: StType, indirection: Any) -> StType:
    """``t`` under blark's ``IndirectionType`` (``POINTER TO POINTER TO``, ``REFERENCE
    TO``)."""
    if indirection is None:
        return t
    for _ in range(int(getattr(indirection, "pointer_depth", 0))):
        t = PointerType(t)
    if getattr(indirection, "reference", False):
        t = PointerType(t, reference=True)
    return t


def spec_code(t: StType) -> str:
    """The layout of ``t`` as a Python literal."""
    return repr(layout(t))


def deref(ctx: PouContext, p: Expr, node: Any) -> Expr:
    """``p^`` (or the target of a reference ``p``)."""
    t = p.type
    if not isinstance(t, PointerType):
        raise ctx.error(f"cannot dereference {node}: ^ needs a POINTER, found {t}", node)
    target = t.target
    try:
        spec = spec_code(target)
    except ValueError as err:
        raise ctx.error(str(err), node) from None
    if isinstance(target, ArrayType):
        return Expr(f"_rt_view({p.code}, {spec})", target)
    if isinstance(target, (StructType, FbType)):
        return Expr(f"_rt_aggregate({p.code}, {spec})", target)
    return Expr(f"_rt_load({p.code}, {spec})", target, deref=f"{p.code}, {spec}")


def pointer_index(exprs: PointerCompiler, p: Expr, el: Any) -> Expr:
    """``p[i]`` of a ``POINTER TO T``: ``(p + i * SIZEOF(T))^``, as TwinCAT allows."""
    assert isinstance(p.type, PointerType)
    subs = list(el.subscripts)
    if len(subs) != 1:
        raise exprs.ctx.error("a pointer takes one subscript", el)
    idx = exprs.rvalue(subs[0])
    if not (isinstance(idx.type, Elementary) and idx.type.is_int):
        raise exprs.ctx.error(f"type mismatch: a pointer's index must be an integer, "
                              f"found {idx.type}", subs[0])
    try:
        size = sizeof(p.type.target)
    except ValueError as err:
        raise exprs.ctx.error(str(err), el) from None
    moved = Expr(f"_rt_ptr_offset({p.code}, ({idx.code}) * {size})", p.type)
    return deref(exprs.ctx, moved, el)


def union_member(ctx: PouContext, u: Expr, t: StType, node: Any) -> Expr:
    """A member of the UNION ``u``: its bytes from offset 0 read and written as ``t``."""
    assert isinstance(u.type, StructType)
    try:
        at = Expr(f"_rt_adr({u.code}, None, 2, {spec_code(u.type)})", PointerType(t))
    except ValueError as err:
        raise ctx.error(str(err), node) from None
    member = deref(ctx, at, node)
    member.var, member.readonly = u.var, u.readonly
    return member


def _split_item(code: str) -> tuple[str, str] | None:
    """``holder[key]`` split at its last top-level subscript."""
    if not code.endswith("]"):
        return None
    depth = 0
    quote = ""
    for i in range(len(code) - 1, -1, -1):
        c = code[i]
        if quote:
            if c == quote:
                quote = ""
            continue
        if c in "'\"":
            quote = c
        elif c == "]":
            depth += 1
        elif c == "[":
            depth -= 1
            if depth == 0:
                return (code[:i], code[i + 1:-1]) if i else None
    return None


def address_of(exprs: PointerCompiler, node: Any, what: str = "ADR") -> Expr:
    """``ADR(x)``: a POINTER TO the type of ``x``."""
    ctx = exprs.ctx
    saved = exprs.raw_references
    exprs.raw_references = False
    try:
        e = exprs.expr(node, lvalue=True)
    finally:
        exprs.raw_references = saved
    if e.const is not None or (e.var is None and not e.deref and not _split_item(e.code)
                               and not _ATTR.match(e.code)):
        raise ctx.error(f"{what} needs a variable, found {node}", node)
    if e.readonly.startswith("cannot assign to the constant") or (
            e.var is not None and e.var.const is not None):
        raise ctx.error(f"{what} of the constant {node}: a constant has no address", node)
    if e.setter or e.part is not None:
        raise ctx.error(f"{what} of {node}: a property or a bit has no address", node)
    ptr = PointerType(e.type)
    if e.deref:  # ADR(p^) is p (``deref`` is "pointer code, layout", the layout last)
        return Expr(e.deref.rsplit(", (", 1)[0], ptr)
    try:
        spec = spec_code(e.type)
    except ValueError as err:
        raise ctx.error(str(err), node) from None
    item = _split_item(e.code)
    attr = _ATTR.match(e.code)
    if e.element_of is not None and e.element_of[1] and e.code == \
            f"{e.element_of[0]}[{e.element_of[1]}]" and not isinstance(e.type, FbType):
        # (An FB instance has no byte image: the pointer holds the instance itself.)
        row, index, row_t = e.element_of
        size = sizeof(e.type)
        return Expr(f"_rt_adr({row}, None, 2, {spec_code(row_t)}, ({index}) * {size})", ptr)
    if isinstance(e.type, (ArrayType, StructType, FbType)):
        # The object itself (stores into it are in place): ADR(a) and ADR(a[1]) name
        # one root.
        return Expr(f"_rt_adr({e.code}, None, 2, {spec})", ptr)
    if item is not None:
        holder, key = item
        return Expr(f"_rt_adr({holder}, {key}, 0, {spec})", ptr)
    if attr is not None:
        return Expr(f"_rt_adr({attr.group(1)}, {attr.group(2)!r}, 1, {spec})", ptr)
    if not e.code.isidentifier():
        raise ctx.error(f"{what} of {node} is not supported here", node)
    ctx.cells.add(e.code)
    return Expr(f"_rt_adr(_c_{e.code}, None, 3, {spec})", ptr)


def cell_lines(ctx: PouContext, level: int, line: int) -> list[tuple[int, str, int]]:
    """Definitions of the cells of the locals whose address is taken."""
    out = []
    for local in sorted(ctx.cells):
        out.append((level, f"def _get_{local}(): return {local}", line))
        out.append((level, f"def _set_{local}(_v):", line))
        out.append((level + 1, f"nonlocal {local}", line))
        out.append((level + 1, f"{local} = _v", line))
        out.append((level, f"_c_{local} = _rt_Cell(_get_{local}, _set_{local})", line))
    return out


def pointer_value(exprs: PointerCompiler, e: Expr, target: PointerType, node: Any) -> str:
    """``e`` stored in a pointer (or reference, by REF=): a pointer or 0."""
    if e.const == 0 and isinstance(e.type, Elementary) and e.type.is_int:
        return "0"
    if isinstance(e.type, PointerType):
        return e.code
    raise exprs.ctx.error(f"type mismatch: a {target} holds ADR(...), another pointer "
                          f"or 0, found {e.type}", node)


def reference_assignment(exprs: PointerCompiler, st: Any) -> tuple[Expr, str]:
    """``r REF= x``: the reference (not its target) and the pointer to store."""
    ctx = exprs.ctx
    exprs.raw_references = True
    try:
        target = exprs.expr(st.variable, lvalue=True)
    finally:
        exprs.raw_references = False
    if not (isinstance(target.type, PointerType) and target.type.reference):
        raise ctx.error(f"REF= needs a REFERENCE TO variable on its left, found "
                        f"{target.type}", st)
    value = st.expression
    lit = exprs.rvalue(value) if isinstance(value, tf.Integer) else None
    if lit is not None and lit.const == 0:
        return target, "0"
    if isinstance(value, tf.SimpleVariable) and not value.dereferenced:
        var = ctx.scope.get(str(value.name).upper())
        if var is not None and isinstance(var.type, PointerType) and var.type.reference:
            exprs.raw_references = True  # r1 REF= r2: r2's location
            try:
                return target, exprs.expr(value).code
            finally:
                exprs.raw_references = False
    ptr = _called_reference(exprs, value)
    if ptr is None:
        ptr = address_of(exprs, value, "REF=")
    want, have = target.type.target, ptr.type.target if isinstance(ptr.type, PointerType) \
        else None
    if str(want) != str(have) and not (isinstance(want, FbType) and isinstance(have, FbType)
                                       and have.derives_from(want.name.upper())):
        raise ctx.error(f"type mismatch in REF=: {target.type} cannot refer to {have}", value)
    return target, ptr.code


def _called_reference(exprs: PointerCompiler, value: Any) -> Expr | None:
    """``r REF= M(...)``: the location a METHOD (or FUNCTION) returns as its ``REFERENCE
    TO`` result; None when ``value`` is not such a call (a call of another result type
    is reported as not a variable)."""
    if not isinstance(value, tf.FunctionCall):
        return None
    result = exprs.expr(value)
    if isinstance(result.type, PointerType) and result.type.reference:
        return Expr(result.code, PointerType(result.type.target))
    return None


def pointer_call(exprs: PointerCompiler, key: str, node: Any) -> Expr | None:
    """``ADR``, ``SIZEOF``, ``__ISVALIDREF``, ``MEMCPY``, ``MEMSET``, ``MEMCMP``; None
    for another name."""
    if key not in _POINTER_CALLS:
        return None
    ctx = exprs.ctx
    params = [p for p in node.parameters]
    if any(getattr(p, "name", None) is not None for p in params):
        values = _formal_arguments(ctx, key, params, node)
    else:
        values = [p.value for p in params]
    want = {"ADR": 1, "SIZEOF": 1, "XSIZEOF": 1, "__ISVALIDREF": 1}.get(key, 3)
    if len(values) != want:
        raise ctx.error(f"{key} takes {want} argument{'s' if want > 1 else ''}", node)
    if key == "ADR":
        return address_of(exprs, values[0])
    if key in ("SIZEOF", "XSIZEOF"):
        return _sizeof(exprs, values[0], key == "XSIZEOF")
    if key == "__ISVALIDREF":
        exprs.raw_references = True
        try:
            e = exprs.expr(values[0])
        finally:
            exprs.raw_references = False
        if isinstance(e.type, InterfaceType):  # holds an instance, or nothing (0)
            return Expr(f"({e.code} is not None)", BOOL)
        if not isinstance(e.type, PointerType):
            raise ctx.error(f"__ISVALIDREF needs a REFERENCE TO (or POINTER TO, or an "
                            f"interface), found {e.type}", node)
        return Expr(f"_rt_isvalidref({e.code})", BOOL)
    ptrs = [_pointer_arg(exprs, values[0], key)]
    if key in ("MEMCPY", "MEMCMP"):
        ptrs.append(_pointer_arg(exprs, values[1], key))
        fill = None
    else:
        fill = exprs.convert(exprs.rvalue(values[1]), _BYTE, values[1], f"input of {key}")
    n = exprs.convert(exprs.rvalue(values[2]), Elementary("UDINT"), values[2],
                      f"input of {key}")
    if key == "MEMCMP":
        return Expr(f"_rt_memcmp({ptrs[0]}, {ptrs[1]}, {n})", Elementary("DINT"))
    if key == "MEMCPY":
        return Expr(f"_rt_memcpy({ptrs[0]}, {ptrs[1]}, {n})", PointerType(_BYTE))
    return Expr(f"_rt_memset({ptrs[0]}, {fill}, {n})", PointerType(_BYTE))


#: Tc2_System's input names of its memory functions, in their order.
_MEMORY_INPUTS = {"MEMCPY": ("DESTADDR", "SRCADDR", "N"),
                  "MEMSET": ("DESTADDR", "FILLBYTE", "N"), "MEMCMP": ("PBUF1", "PBUF2", "N")}


def _formal_arguments(ctx: PouContext, key: str, params: list[Any], node: Any) -> list[Any]:
    """The values of a call with formal arguments (``MEMCPY(destAddr := ADR(a), srcAddr
    := ADR(b), n := SIZEOF(a))``), in the function's order."""
    names = _MEMORY_INPUTS.get(key)
    if names is None or any(getattr(p, "name", None) is None for p in params):
        raise ctx.error(f"{key} takes positional arguments", node)
    given = {str(p.name.name).upper(): p.value for p in params}
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ctx.error(f"{key} has no input {unknown[0]!r} (its inputs: "
                        f"{', '.join(names)})", node)
    missing = [n for n in names if n not in given]
    if missing:
        raise ctx.error(f"{key} needs its input {missing[0]}", node)
    return [given[n] for n in names]


def _pointer_arg(exprs: PointerCompiler, node: Any, key: str) -> str:
    e = exprs.rvalue(node)
    if not isinstance(e.type, PointerType):
        raise exprs.ctx.error(f"{key} needs addresses (ADR(x) or a pointer), found "
                              f"{e.type}", node)
    return e.code


def _sizeof(exprs: PointerCompiler, node: Any, xsize: bool = False) -> Expr:
    ctx = exprs.ctx
    t: StType | None = None
    if isinstance(node, tf.SimpleVariable) and not node.dereferenced:
        key = str(node.name).upper()
        if key not in ctx.scope and key not in ctx.library.globals:
            t = _type_named(ctx, key)
    if t is None:
        saved = exprs.raw_references
        exprs.raw_references = True  # SIZEOF of a reference is its target's (below)
        try:
            t = exprs.expr(node).type
        finally:
            exprs.raw_references = saved
        if isinstance(t, PointerType) and t.reference:
            t = t.target
    try:
        n = sizeof(t)
    except ValueError as err:
        raise ctx.error(str(err), node) from None
    # Beckhoff: the smallest unsigned type that holds the size (XSIZEOF: ULINT on x64).
    name = "ULINT" if xsize else ("USINT" if n < 256 else "UINT" if n < 65536 else "UDINT"
                                  if n < 2**32 else "ULINT")
    return Expr(repr(n), Elementary(name), const=n)


def _type_named(ctx: PouContext, key: str) -> StType | None:
    """The type ``SIZEOF(T)`` names (upper case), None when ``key`` names none."""
    key = TYPE_ALIASES.get(key, key)
    if key in ("STRING", "WSTRING"):
        return Elementary(key, DEFAULT_STRING_LENGTH)
    if key in ELEMENTARY_NAMES or key in ("DATE", "DT", "TOD"):
        return Elementary(key)
    return ctx.library.types.get(key) or ctx.library.fb_types.get(key)


def pointer_arith(ctx: PouContext, op: str, a: Expr, b: Expr, node: Any) -> Expr | None:
    """``p + n``, ``n + p``, ``p - n`` (bytes) and ``p - q``; None when neither is a
    pointer."""
    pa, pb = isinstance(a.type, PointerType), isinstance(b.type, PointerType)
    if not (pa or pb):
        return None

    def is_int(e: Expr) -> bool:
        return isinstance(e.type, Elementary) and e.type.is_int

    if pa and pb and op == "-":
        return Expr(f"_rt_ptr_diff({a.code}, {b.code})", Elementary("LINT"))
    if pa and is_int(b) and op in ("+", "-"):
        n = b.code if op == "+" else f"-({b.code})"
        return Expr(f"_rt_ptr_offset({a.code}, {n})", a.type)
    if pb and is_int(a) and op == "+":
        return Expr(f"_rt_ptr_offset({b.code}, {a.code})", b.type)
    raise ctx.error(f"type mismatch: pointer arithmetic is pointer + integer, pointer - "
                    f"integer or pointer - pointer, found {a.type} {op} {b.type}", node)


def pointer_compare(ctx: PouContext, py: str, a: Expr, b: Expr, node: Any) -> Expr | None:
    """``p = q``, ``p <> 0``, ``p < q`` (same variable); None when neither is a
    pointer."""
    pa, pb = isinstance(a.type, PointerType), isinstance(b.type, PointerType)
    if not (pa or pb):
        return None
    for e, is_ptr in ((a, pa), (b, pb)):
        if not is_ptr and e.const != 0:
            raise ctx.error(f"type mismatch: a pointer compares with a pointer or 0, "
                            f"found {e.type}", node)
    if py in ("==", "!="):
        return Expr(f"({a.code} {py} {b.code})", BOOL)
    return Expr(f"(_rt_ptr_diff({a.code}, {b.code}) {py} 0)", BOOL)
