"""INTERFACEs and ``IMPLEMENTS`` (IEC 61131-3 3rd edition 6.6.6, as TwinCAT has them).

An INTERFACE lists METHODs and PROPERTYs, declared after it as they are after a block,
without bodies; it may EXTEND other interfaces. A block that IMPLEMENTS interfaces
(several, and its base's) must have each of their methods with the same signature and
each of their properties with the same type and accessors (an ABSTRACT block may leave
them to the blocks that extend it).

A variable of an interface type holds an instance of a block that implements it (or
nothing: 0, its initial value): ``itf := fbCircle`` stores the instance, not a copy,
``itf := other`` copies the reference, ``itf = 0`` and ``itf <> 0`` test it. A call
through it, ``itf.Area()`` or ``itf.P``, runs the method of the instance's block
(dynamic dispatch); through an interface that holds no instance it is a block error
naming the ST line.
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text.errors import StDiagnostics
from io_config.structured_text.inheritance import same_signature
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.symbols import Library
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import BOOL, FbType, InterfaceType


def instance_code(inst: Expr) -> str:
    """The Python of the instance an expression names: through an interface, the
    instance it holds, or the error of one that holds none."""
    if isinstance(inst.type, InterfaceType):
        return f"({inst.code} or _rt_no_instance({inst.type.name!r}))"
    return inst.code


def owner_name(library: Library, key: str) -> str:
    """The name, as declared, of the block or interface ``key`` (upper case)."""
    fb = library.fb_types.get(key)
    if fb is not None:
        return fb.name
    t = library.types.get(key)
    return t.name if isinstance(t, InterfaceType) else key


def interface_value(ctx: PouContext, e: Expr, target: InterfaceType, node: Any) -> str:
    """The code storing ``e`` in a variable of interface ``target``: an instance of a
    block that implements it, an interface that is or extends it, or 0.

    Raises
    ------
    StSemanticError
        For anything else.
    """
    key = target.name.upper()
    if e.const == 0 and not isinstance(e.const, bool):
        return "None"
    if isinstance(e.type, FbType):
        if e.type.implements(key):
            return e.code
        raise ctx.error(f"type mismatch: {e.type.name} does not IMPLEMENT {target.name}",
                        node)
    if isinstance(e.type, InterfaceType):
        if e.type.extends(key):
            return e.code
        raise ctx.error(f"type mismatch: {e.type.name} is not {target.name} and does not "
                        "EXTEND it", node)
    raise ctx.error(f"type mismatch: an {target.name} holds an instance of a block that "
                    f"implements it (or 0), found {e.type}", node)


def interface_compare(ctx: PouContext, op: str, a: Expr, b: Expr, node: Any) -> Expr | None:
    """``itf = 0``, ``itf <> other``: whether two interfaces hold the same instance;
    None when neither operand is an interface."""
    if not (isinstance(a.type, InterfaceType) or isinstance(b.type, InterfaceType)):
        return None
    if op not in ("=", "<>"):
        raise ctx.error(f"type mismatch: interfaces are compared with = and <> only, not "
                        f"{op}", node)
    codes = []
    for e in (a, b):
        if isinstance(e.type, InterfaceType):
            codes.append(e.code)
        elif e.const == 0 and not isinstance(e.const, bool):
            codes.append("None")
        else:
            raise ctx.error(f"type mismatch: cannot compare {a.type} with {b.type}", node)
    return Expr(f"({codes[0]} {'is' if op == '=' else 'is not'} {codes[1]})", BOOL)


def implemented(fb: FbType) -> list[str]:
    """The interfaces (upper case) an instance of ``fb`` can be queried for: those it
    and its bases implement, and the interfaces they extend."""
    found: list[str] = []

    def add(itf: InterfaceType) -> None:
        if itf.name.upper() not in found:
            found.append(itf.name.upper())
        for base in itf.bases:
            add(base)

    for itf in _all_interfaces(fb):
        add(itf)
    return found


def query_interface(ctx: PouContext, src: Expr, dest: Expr, store: str, tmp: str,
                    node: Any) -> Expr:
    """``__QUERYINTERFACE(itfSource, itfDest)``: TRUE, and ``itfDest`` given the
    instance, when the instance ``itfSource`` holds implements ``itfDest``'s interface;
    FALSE otherwise (``itfDest`` unchanged).

    Parameters
    ----------
    store
        The expression that stores ``tmp`` in ``dest``.
    tmp
        A fresh temporary, the instance.

    Raises
    ------
    StSemanticError
        When the source is no interface or instance, or the destination no interface.
    """
    if not isinstance(src.type, (InterfaceType, FbType)):
        raise ctx.error(f"__QUERYINTERFACE: the source must be an interface or an "
                        f"instance, found {src.type}", node)
    if not isinstance(dest.type, InterfaceType):
        raise ctx.error(f"__QUERYINTERFACE: the destination must be an interface "
                        f"variable, found {dest.type}", node)
    name = dest.type.name.upper()
    test = (f"(({tmp} := {src.code}) is not None and {name!r} in "
            f"getattr(type({tmp}), 'st_interfaces', ()))")
    return Expr(f"({test} and ({store}, True)[-1])", BOOL)


# -- the declarations ---------------------------------------------------------------


def link_interfaces(library: Library, declared: list[tuple[str, Any, str]],
                    diag: StDiagnostics) -> None:
    """Give each INTERFACE (name, node, file) the interfaces it EXTENDS and their
    methods and properties beside its own."""
    done: set[str] = set()

    def visit(key: str, path: tuple[str, ...]) -> None:
        if key in done:
            return
        name, node, file = by_key[key]
        itf = library.types[key]
        assert isinstance(itf, InterfaceType)
        extends = getattr(node, "extends", None)
        for base_token in (extends.interfaces if extends is not None else []):
            base = library.types.get(library.local_name(str(base_token)).upper())
            line, col = position(node)
            if not isinstance(base, InterfaceType):
                diag.add(file, line, col, f"{name} EXTENDS {base_token}: there is no "
                         f"INTERFACE {base_token} to extend")
                continue
            if base.name.upper() in (*path, key):
                diag.add(file, line, col, f"{name} EXTENDS {base_token}: the interfaces "
                         "extend each other in a circle")
                continue
            visit(base.name.upper(), (*path, key))
            itf.bases.append(base)
            bkey = base.name.upper()
            library.methods[key] = {**library.methods.get(bkey, {}),
                                    **library.methods.get(key, {})}
            library.properties[key] = {**library.properties.get(bkey, {}),
                                       **library.properties.get(key, {})}
        done.add(key)

    by_key = {name.upper(): (name, node, file) for name, node, file in declared}
    for key in by_key:
        visit(key, ())


def check_implements(library: Library, blocks: list[tuple[str, Any, str]],
                     diag: StDiagnostics) -> None:
    """Give each block (name, node, file) the interfaces it IMPLEMENTS and check that
    it has their methods and properties."""
    for name, node, file in blocks:
        key = name.upper()
        fb = library.fb_types[key]
        implements = getattr(node, "implements", None)
        line, col = position(node)
        for token in (implements.interfaces if implements is not None else []):
            itf = library.types.get(library.local_name(str(token)).upper())
            if not isinstance(itf, InterfaceType):
                diag.add(file, line, col, f"{name} IMPLEMENTS {token}: there is no "
                         f"INTERFACE {token}")
                library.broken.add(key)
                continue
            fb.interfaces.append(itf)
        if fb.abstract:
            continue
        methods = library.methods.get(key, {})
        properties = library.properties.get(key, {})
        for itf in _all_interfaces(fb):
            ikey = itf.name.upper()
            for mkey, sig in library.methods.get(ikey, {}).items():
                have = methods.get(mkey)
                problem = ""
                if have is None or have.abstract:
                    problem = "has no METHOD"
                elif not same_signature(have, sig):
                    problem = "has another signature for the METHOD"
                if problem:
                    diag.add(file, line, col, f"{name} IMPLEMENTS {itf.name} but {problem} "
                             f"{owner_name(library, sig.owner)}.{sig.name}")
                    library.broken.add(key)
            for pkey, prop in library.properties.get(ikey, {}).items():
                own = properties.get(pkey)
                missing = own is None or str(own.type) != str(prop.type) or (
                    prop.get is not None and own.get is None) or (
                    prop.set is not None and own.set is None)
                if missing:
                    accessors = " and ".join(k for k in ("GET", "SET")
                                             if getattr(prop, k.lower()) is not None)
                    diag.add(file, line, col, f"{name} IMPLEMENTS {itf.name} but has no "
                             f"PROPERTY {prop.name} : {prop.type} with its {accessors}")
                    library.broken.add(key)


def _all_interfaces(fb: FbType) -> list[InterfaceType]:
    found: list[InterfaceType] = []
    block: FbType | None = fb
    while block is not None:
        found.extend(block.interfaces)
        block = block.base
    return found
