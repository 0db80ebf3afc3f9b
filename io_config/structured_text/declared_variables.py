"""The variables a POU declares (pass 1 and code generation): its sections, the
variables it inherits from the block it EXTENDS, its VAR_EXTERNALs, each variable's
storage, and a FUNCTION's or METHOD's signature made of them."""

from __future__ import annotations

from typing import Any

from blark import transform as tf

from io_config.structured_text.construct_names import unsupported, unsupported_kind
from io_config.structured_text.declaration_values import (
    constant_value,
    declared_type,
    variable_name,
)
from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.inheritance import instance_check
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pou_nodes import PouNode
from io_config.structured_text.pragmas import PARAM_PRAGMA
from io_config.structured_text.symbols import FunctionSig, Library, VarInfo, VarKind, py_local
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    FbType,
    StructType,
    StType,
    is_scalar,
    port_iec_type,
)
from runtime.function_block import FunctionBlock

_SECTION_KIND = {
    tf.InputDeclarations: VarKind.INPUT,
    tf.OutputDeclarations: VarKind.OUTPUT,
    tf.InputOutputDeclarations: VarKind.INOUT,
    tf.TemporaryVariableDeclarations: VarKind.TEMP,
    tf.FunctionVariableDeclarations: VarKind.LOCAL,
    tf.StaticDeclarations: VarKind.LOCAL,
    tf.MethodInstanceVariableDeclarations: VarKind.INST,
}
_RESERVED = frozenset(dir(FunctionBlock)) | {"name", "st_file", "st_pou", "st_source",
                                              "st_line", "st_init"}


class VariableDeclarations:
    """Declares the variables of the POUs of a library."""

    def __init__(self, library: Library, diag: StDiagnostics) -> None:
        self.library = library
        self.diag = diag
        #: The POUs by name (upper case): the block a block EXTENDS.
        self.pou_nodes: dict[str, PouNode] = {}
        self.globals_known = False  # VAR_GLOBALs come after the POUs' signatures

    def variables(self, pou: PouNode, ctx: PouContext) -> list[VarInfo]:
        """The variables ``pou`` declares, in ``ctx``'s scope (the signature pass and
        the code generator each declare them in a context of their own)."""
        resolver = TypeResolver(ctx)
        out: list[VarInfo] = self._inherited(pou, ctx)
        # Constants first: array bounds may name a constant declared further down.
        blocks = sorted(pou.node.declarations, key=lambda b: not (
            isinstance(b, tf.VariableDeclarations) and "constant" in str(b.attrs or "").lower()))
        for block in blocks:
            kind = _SECTION_KIND.get(type(block))
            if isinstance(block, tf.VariableDeclarations):
                attrs = str(block.attrs or "").lower()
                kind = VarKind.CONSTANT if "constant" in attrs else VarKind.LOCAL
            if isinstance(block, tf.ExternalVariableDeclarations):
                self._externals(block, ctx)
                continue
            if isinstance(block, tf.StaticDeclarations) and pou.kind == "METHOD":
                line, col = position(block)
                self.diag.add(ctx.file, line, col, "VAR_STAT in a METHOD is not supported: "
                              "use VAR_INST (kept in the instance between calls)")
                continue
            if kind is VarKind.INST and pou.kind != "METHOD":
                line, col = position(block)
                self.diag.add(ctx.file, line, col, "VAR_INST is only allowed in a METHOD")
                continue
            if kind is None:
                line, col = position(block)
                self.diag.add(ctx.file, line, col, unsupported(block, "as a declaration "
                                                               "section"))
                continue
            marked = _parameter_items(block)
            for decl in block.items:
                try:
                    out.extend(self._declare(decl, kind, resolver, ctx, pou,
                                             id(decl) in marked))
                except StSemanticError as err:
                    ctx.report(err, decl)
        return out

    def _inherited(self, pou: PouNode, ctx: PouContext) -> list[VarInfo]:
        """The variables a block has from the block it EXTENDS (and that one's base),
        bar their VAR_TEMP, declared in ``ctx`` before its own (checked with the base)."""
        fb = self.library.fb_types.get(pou.name.upper()) if pou.kind == \
            "FUNCTION_BLOCK" else None
        if fb is None or fb.base is None:
            return []
        base = self.pou_nodes[fb.base.name.upper()]
        quiet = PouContext(self.library, StDiagnostics(), base.file, base.name, base.kind)
        found = [v for v in self.variables(base, quiet) if v.kind is not VarKind.TEMP]
        ctx.local_enums.extend(quiet.local_enums)
        for v in found:
            ctx.scope[v.name.upper()] = v
        return found

    def _externals(self, block: Any, ctx: PouContext) -> None:
        """``VAR_EXTERNAL``: names a ``VAR_GLOBAL`` (or global constant) of the library,
        which the POU can use anyway; one that does not exist is an error."""
        lib = self.library
        if not self.globals_known:
            return
        for item in block.items:
            key = str(item.name).upper()
            if key not in lib.globals and key not in lib.constants:
                line, col = position(item)
                self.diag.add(ctx.file, line, col, f"VAR_EXTERNAL {item.name}: there is no "
                              f"VAR_GLOBAL {item.name}")

    def _declare(self, decl: Any, kind: VarKind, resolver: TypeResolver, ctx: PouContext,
                 pou: PouNode, param: bool) -> list[VarInfo]:
        line, col = position(decl)
        if isinstance(decl, tf.FunctionBlockNameDeclaration):
            t = resolver.resolve(decl.spec, decl)
            names = [str(v) for v in decl.variables]
            value: Any = decl.init
        elif isinstance(decl, tf.FunctionBlockInvocationDeclaration):
            t = resolver.resolve(decl.init.name.name, decl)
            names = [str(v) for v in decl.variables]
            value = decl.init
        elif isinstance(decl, tf.EdgeDeclaration):
            raise ctx.error("R_EDGE / F_EDGE declarations are not supported", decl)
        else:
            t, value = declared_type(decl.init, resolver, decl)
            names = [variable_name(v) for v in decl.variables]
            located = [v for v in decl.variables if getattr(v, "location", None) is not None]
            if located:
                # Not plain memory: ignoring the address would leave it unconnected.
                where = located[0].location
                kind_name = ("IncompleteLocatedVariableDeclarations" if isinstance(
                    where, tf.IncompleteLocation) else "LocatedVariableDeclarations")
                raise ctx.error(f"{variable_name(located[0])} {where}: "
                                + unsupported_kind(kind_name), decl)
        if isinstance(t, FbType) and kind is not VarKind.INOUT:
            instance_check(ctx, t, ", ".join(names), decl)
        if isinstance(t, StructType) and t.generic and (
                kind is not VarKind.INPUT or pou.kind not in ("FUNCTION", "METHOD")):
            raise ctx.error(f"{t.generic} is only allowed as a VAR_INPUT of a FUNCTION or "
                            "METHOD", decl)
        if isinstance(t, ArrayType) and t.open and (
                kind is not VarKind.INOUT or pou.kind not in ("FUNCTION", "METHOD")):
            raise ctx.error("ARRAY[*] is only allowed in the VAR_IN_OUT of a FUNCTION or "
                            "METHOD (its bounds are the caller's array's)", decl)
        out = []
        for n in names:
            key = n.upper()
            if key in ctx.scope:
                raise ctx.error(f"{n!r} is declared twice", decl)
            port = (pou.kind == "FUNCTION_BLOCK" and kind in (VarKind.INPUT, VarKind.OUTPUT)
                    and port_shape(t) is not None and n not in _RESERVED)
            if kind is VarKind.INST:
                storage = f"_vi_{pou.name.upper()}_{key}"  # in the instance
            elif pou.kind in ("FUNCTION", "METHOD"):
                storage = ""
            elif port or kind is VarKind.INOUT:
                storage = n
            else:
                storage = f"_v_{key}"
            info = VarInfo(n, t, kind, storage, py_local(n), port=port,
                           param=param and kind is VarKind.INPUT, init=value, line=line,
                           column=col)
            if kind is VarKind.CONSTANT and is_scalar(t):
                info.const = constant_value(resolver, t, value, decl)
            ctx.scope[key] = info
            out.append(info)
        return out

    def signature(self, pou: PouNode, ctx: PouContext, sig: FunctionSig) -> None:
        """The inputs, in-outs and outputs of a FUNCTION or METHOD ``pou`` into
        ``sig``: inputs and in-outs in declaration order (the positional arguments),
        the defaults of the scalar inputs, outputs then scalar in-outs copied back."""
        resolver = TypeResolver(ctx)
        inouts: list[tuple[str, StType]] = []
        for v in self.variables(pou, ctx):
            if v.kind is VarKind.OUTPUT:
                sig.copied_back.append((v.name.upper(), v.type))
            if v.kind in (VarKind.INPUT, VarKind.INOUT):
                sig.inputs.append((v.name.upper(), v.type))
                if v.kind is VarKind.INOUT:
                    sig.inouts.add(v.name.upper())
                    if is_scalar(v.type):
                        inouts.append((v.name.upper(), v.type))
                elif is_scalar(v.type):
                    sig.defaults[v.name.upper()] = resolver.init_code(v.type, v.init,
                                                                      pou.node)
        sig.copied_back.extend(inouts)  # outputs first, then the scalar in-outs


def _parameter_items(block: Any) -> set[int]:
    """Ids of the declarations of ``block`` that an ``{attribute 'parameter'}`` precedes.

    blark attaches a pragma to the declaration when it starts the line and to the
    section otherwise; either way it belongs to the next declaration after it.
    """
    items = list(block.items)
    marked: set[int] = set()
    for item in items:
        if any(PARAM_PRAGMA.search(str(c)) for c in (item.meta.comments or [])):
            marked.add(id(item))
    for c in getattr(block.meta, "comments", None) or []:
        if not PARAM_PRAGMA.search(str(c)):
            continue
        where = (getattr(c, "line", 0) or 0, getattr(c, "column", 0) or 0)
        for item in items:
            if position(item) > where:
                marked.add(id(item))
                break
    return marked


def port_shape(t: StType) -> tuple[int, ...] | None:
    """Shape of a port of type ``t``; None when ``t`` cannot be a port."""
    if isinstance(t, ArrayType):
        if len(t.bounds) != 1 or port_iec_type(t.elem) is None or (
                isinstance(t.elem, Elementary) and t.elem.is_string):
            return None
        lo, hi = t.bounds[0]
        return (hi - lo + 1,)
    return () if port_iec_type(t) is not None else None
