"""``EXTENDS`` of function blocks (IEC 61131-3 3rd edition 6.6.5.6, as TwinCAT has it).

A block that extends another has the base's variables (before its own; declaring one
of them again is an error), methods and properties, and its own body replaces the
base's, which ``SUPER^()`` runs. A method of the same name overrides the base's, with
the same signature; methods are virtual: the base's body calling ``M()`` runs the
override of the instance's block. ``SUPER^.M()`` runs the base's. ``ABSTRACT`` blocks
have no instances, ``ABSTRACT`` methods must be overridden by every block that is not
abstract, ``FINAL`` blocks are not extended and ``FINAL`` methods not overridden.

The generated classes inherit: the base's class is the derived one's Python base, so
methods dispatch as Python's do and the variables keep one key in every block.
"""

from __future__ import annotations

from typing import Any

from blark import transform as tf

from io_config.structured_text.errors import StDiagnostics
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.symbols import Library, MethodSig
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import FbType


def flags(node: Any) -> tuple[bool, bool]:
    """(ABSTRACT, FINAL) of a FUNCTION_BLOCK or METHOD node."""
    access = getattr(node, "access", None)
    if access is None:
        return False, False
    return bool(access & tf.AccessSpecifier.abstract), bool(access & tf.AccessSpecifier.final)


def base_name(node: Any) -> str:
    """The block a FUNCTION_BLOCK node EXTENDS ('' when none)."""
    extends = getattr(node, "extends", None)
    if extends is None or not extends.interfaces:
        return ""
    return str(extends.interfaces[0])


def link_bases(library: Library, blocks: list[tuple[str, Any, str]],
               diag: StDiagnostics) -> list[str]:
    """Give every FB type of ``blocks`` (name, node, file) its base and flags; the
    names in an order where each base comes before the blocks that extend it.

    A base that does not exist, is FINAL, is a standard block, or extends its own
    extension is reported at the block; the block is then compiled without it.
    """
    by_key = {name.upper(): (name, node, file) for name, node, file in blocks}
    for name, node, _file in blocks:
        fb = library.fb_types[name.upper()]
        fb.abstract, fb.final = flags(node)
    for name, node, file in blocks:
        base = library.local_name(base_name(node))
        if not base:
            continue
        line, col = position(node)
        target = library.fb_types.get(base.upper())
        problem = ""
        if target is None or base.upper() not in by_key:
            problem = f"there is no FUNCTION_BLOCK {base} to extend" if target is None \
                else f"{target.name} is a standard block, which cannot be extended"
        elif target.final:
            problem = f"{target.name} is FINAL: no block can extend it"
        if problem:
            diag.add(file, line, col, f"{name} EXTENDS {base}: {problem}")
            library.broken.add(name.upper())
            continue
        library.fb_types[name.upper()].base = target
    order: list[str] = []
    state: dict[str, int] = {}  # 1 visiting, 2 done

    def visit(key: str) -> None:
        if state.get(key) == 2:
            return
        if state.get(key) == 1:
            name, node, file = by_key[key]
            line, col = position(node)
            diag.add(file, line, col, f"{name} EXTENDS {base_name(node)}: the blocks "
                     "extend each other in a circle")
            library.fb_types[key].base = None
            library.broken.add(key)
            return
        state[key] = 1
        base = library.fb_types[key].base
        if base is not None:
            visit(base.name.upper())
        state[key] = 2
        order.append(by_key[key][0])

    for name, _node, _file in blocks:
        visit(name.upper())
    return order


def merge_members(library: Library, order: list[str], where: dict[str, tuple[Any, str]],
                  diag: StDiagnostics) -> None:
    """Give each block (in ``order``, bases first) its base's methods and properties
    beside its own, checking overrides, FINAL and ABSTRACT.

    Parameters
    ----------
    where
        Upper-case block name -> (node, file), for messages.
    """
    for name in order:
        key = name.upper()
        fb = library.fb_types[key]
        own = library.methods.get(key, {})
        if fb.base is not None:
            base_key = fb.base.name.upper()
            inherited = library.methods.get(base_key, {})
            for mkey, sig in own.items():
                over = inherited.get(mkey)
                if over is not None:
                    _check_override(library, fb, sig, over, diag, where[key][1])
            library.methods[key] = {**inherited, **own}
            props = library.properties.get(base_key, {})
            if props:
                library.properties[key] = {**props, **library.properties.get(key, {})}
        if not fb.abstract:
            for sig in library.methods.get(key, {}).values():
                if not sig.abstract:
                    continue
                node, file = where[key]
                line, col = position(node)
                if sig.owner == key:
                    message = (f"{fb.name} is not ABSTRACT: its METHOD {sig.name} cannot "
                               "be ABSTRACT")
                else:
                    message = (f"{fb.name} is not ABSTRACT but does not implement the "
                               f"ABSTRACT METHOD {library.fb_types[sig.owner].name}."
                               f"{sig.name}")
                diag.add(file, line, col, message)
                library.broken.add(key)


def _check_override(library: Library, fb: FbType, sig: MethodSig, over: MethodSig,
                    diag: StDiagnostics, file: str) -> None:
    base = library.fb_types[over.owner].name
    problem = ""
    if over.final:
        problem = f"{base}.{over.name} is FINAL: it cannot be overridden"
    elif not same_signature(sig, over):
        problem = (f"it overrides {base}.{over.name} with another signature (the same "
                   "inputs, outputs, in-outs and result are needed)")
    if problem:
        diag.add(file, sig.line, sig.column, f"METHOD {fb.name}.{sig.name}: {problem}")
        library.broken.add(fb.name.upper())


def same_signature(a: MethodSig, b: MethodSig) -> bool:
    """Whether two methods take the same inputs and in-outs (names and types, in order)
    and give the same outputs and result."""
    def shape(m: MethodSig) -> tuple[Any, ...]:
        return (str(m.result), [(n, str(t)) for n, t in m.inputs],
                [(n, str(t)) for n, t in m.copied_back], sorted(m.inouts))
    return shape(a) == shape(b)


def super_expr(ctx: PouContext, node: Any) -> Expr | None:
    """``SUPER^``: the instance seen as its base block (its methods are the base's);
    None when ``node`` is not ``SUPER^``.

    Raises
    ------
    StSemanticError
        In a block that extends none.
    """
    if str(node.name).upper() != "SUPER" or not node.dereferenced or ctx.this is None:
        return None
    if ctx.this.base is None:
        raise ctx.error(f"SUPER^ in {ctx.this.name}, which EXTENDS no block", node)
    return Expr(f"super({ctx.this.py_name}, self)", ctx.this.base)


def instance_check(ctx: PouContext, t: FbType, var: str, where: Any) -> None:
    """Refuse an instance of an ABSTRACT block.

    Raises
    ------
    StSemanticError
        When ``t`` is ABSTRACT.
    """
    if t.abstract:
        raise ctx.error(f"{var} : {t.name}: {t.name} is ABSTRACT, it has no instances "
                        "(declare one of a block that EXTENDS it)", where)
