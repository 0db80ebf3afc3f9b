"""The Python of a METHOD: a method ``m_NAME(self, ctx, inputs...)`` of its block's
class (see :mod:`~io_config.structured_text.methods` for the semantics).

Like a block's ``call``, it copies the instance variables it uses into Python locals
and writes back the scalars it assigned when it returns (unless its body calls methods
of its own instance: then they are used in place); its own VAR and VAR_TEMP start at
their initial values, its inputs are its arguments and it returns its result, then its
outputs and scalar in-outs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.expressions import ExpressionCompiler
from io_config.structured_text.methods import MethodNode, calls_this, in_place, is_in_place
from io_config.structured_text.open_arrays import prologue_lines
from io_config.structured_text.pointer_code import cell_lines, uses_addresses
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pou_nodes import PouNode
from io_config.structured_text.statements import Line, StatementCompiler
from io_config.structured_text.symbol_index import SymbolIndex
from io_config.structured_text.symbols import MethodSig, VarInfo, VarKind, py_local
from io_config.structured_text.types import Elementary, FbType, is_scalar

#: The code generator's initial value of a variable: (variable, resolver, context).
InitCode = Callable[[VarInfo, TypeResolver, PouContext], str]


def method_context(index: SymbolIndex, pou: PouNode, method: MethodNode,
                   sig: MethodSig) -> tuple[PouContext, list[VarInfo], list[VarInfo]]:
    """The context of the body of ``method`` of ``pou``, its own variables and the
    block's it sees: the block's (bar its VAR_TEMP) and its own VAR_INST, hidden by its
    own declarations of the same names; its result variable is its name."""
    fb = index.library.fb_types[pou.name.upper()]
    # The declarations were checked (and reported) with the block and the signature.
    quiet = PouContext(index.library, StDiagnostics(), pou.file, pou.name, pou.kind)
    block = [v for v in index.variables(pou, quiet) if v.kind is not VarKind.TEMP]
    block.extend(dataclasses.replace(v) for v in sig.inst_vars)
    key = pou.name.upper()
    methods = index.library.methods.get(key, {})
    properties = index.library.properties.get(key, {})
    if calls_this(method.node.body, methods, properties, True) or \
            uses_addresses(method.node.body):
        in_place(block)
    own_ctx = PouContext(index.library, StDiagnostics(), method.file, method.name,
                         "METHOD")
    own = [v for v in index.variables(index.method_pou(method), own_ctx)
           if v.kind is not VarKind.INST]
    ctx = index.ctx(method.file, "METHOD", f"{pou.name}.{method.name}")
    ctx.local_enums = quiet.local_enums + own_ctx.local_enums
    ctx.this = fb
    ctx.this_vars = {v.name.upper(): v for v in block}
    ctx.scope = {**ctx.this_vars, **{v.name.upper(): v for v in own}}
    if sig.result is not None:
        ctx.scope[sig.name.upper()] = VarInfo(sig.name, sig.result, VarKind.RESULT, "",
                                              py_local(sig.name))
    declared = {v.name.upper() for v in own}
    for n, t in sig.inputs:
        if n not in declared:  # a property's SET: the value, named as the property
            ctx.scope[n] = VarInfo(sig.name, t, VarKind.INPUT, "", py_local(n))
    return ctx, own, block


def local_lines(result_type: Any, result: str, name: str, node: Any,
                variables: list[VarInfo], indent: int, resolver: TypeResolver,
                ctx: PouContext, init_code: InitCode) -> list[Line]:
    """The first lines of a FUNCTION's or METHOD's Python body: its result and its own
    variables at their initial values, its array inputs copied.

    Parameters
    ----------
    result_type
        The result's type (None: no result); an FB type gives a new instance each call,
        that the body assigns.
    result
        The result's Python local.
    name
        The POU's or METHOD's ST name (an FB result instance's name).
    node
        The POU's or METHOD's node (errors and the first line).
    variables
        Its own variables.
    indent
        Indent of the body's lines.
    """
    line0 = position(node)[0]
    lines: list[Line] = []
    if result_type is not None:
        init = (resolver.init_code(result_type, None, node)
                if not isinstance(result_type, FbType) else
                f"{result_type.py_name}({name!r})")
        lines.append((indent, f"{result} = {init}", line0))
    for v in variables:
        if v.kind in (VarKind.INPUT, VarKind.INOUT) or v.const is not None:
            continue
        try:
            lines.append((indent, f"{v.local} = {init_code(v, resolver, ctx)}", v.line))
        except StSemanticError as err:
            ctx.report(err, v)
    for v in variables:
        if v.kind is VarKind.INPUT and not is_scalar(v.type):
            # Inputs are passed by value: a callee must not change the caller's array.
            lines.append((indent, f"{v.local} = _copy.deepcopy({v.local})", v.line))
    return lines


def method_lines(index: SymbolIndex, pou: PouNode, method: MethodNode, sig: MethodSig,
                 init_code: InitCode) -> list[Line]:
    """The lines (at class level) of the Python method of ``method``.

    Parameters
    ----------
    index
        The symbols (pass 1).
    pou
        The block the method belongs to.
    method, sig
        The METHOD and its signature.
    init_code
        The code generator's initial value of a variable (FB instances included).
    """
    ctx, own, block = method_context(index, pou, method, sig)
    line0 = position(method.node)[0]
    result = py_local(sig.name)
    ret = f"return {result}" if sig.result is not None else "return None"
    if sig.copied_back:
        returned = [result if sig.result is not None else "None",
                    *(py_local(n) for n, _ in sig.copied_back)]
        ret = f"return ({', '.join(returned)})"
    exprs = ExpressionCompiler(ctx)
    body = StatementCompiler(ctx, exprs, ret)
    body.block(method.node.body, 3)
    resolver = TypeResolver(ctx)
    params = ", ".join(["self", "ctx", *(py_local(n) for n, _ in sig.inputs)])
    L: list[Line] = [(1, f"def {sig.attr}({params}):", line0),
                     (2, "_d = self.__dict__", line0)]
    L.extend(local_lines(sig.result, result, sig.name, method.node, own, 2, resolver, ctx,
                         init_code))
    seen = [v for v in block if ctx.scope.get(v.name.upper()) is v and v.const is None
            and not is_in_place(v)]
    for v in seen:
        if v.name.upper() in ctx.used:
            src = f"_d[{v.key!r}]"
            if v.port and isinstance(v.type, Elementary) and v.type.is_int:
                src = f"int({src})"
            L.append((2, f"{v.local} = {src}", v.line))
    L.extend(prologue_lines(own, 2))
    L.extend(cell_lines(ctx, 2, line0))
    L.append((2, "try:", line0))
    L.extend(body.lines)
    L.append((2, "except _StRuntimeError:", line0))
    L.append((3, "raise", line0))
    L.append((2, "except Exception as _err:", line0))
    L.append((3, "raise _rt_st_error(_err, _FILE, _LINES) from _err", line0))
    back = [v for v in seen if v.name.upper() in ctx.assigned and is_scalar(v.type)]
    if back:
        L.append((2, "finally:", line0))
        for v in back:
            L.append((3, f"_d[{v.key!r}] = {v.local}", v.line))
    L.append((2, ret, line0))
    return L
