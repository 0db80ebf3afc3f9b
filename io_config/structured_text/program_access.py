"""``prog.var`` and ``prog();``: other POUs name a PROGRAM's variables and call it.

A PROGRAM exists once (its instance: :func:`~function_blocks.st_runtime.st_program.
program_instance`). As in TwinCAT, another POU reads any of its variables as
``prog.var`` and writes its inputs and ``VAR``s (not its outputs, as of an FB
instance, nor its constants), and calls it as a statement with an FB call's arguments.
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import VarKind
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import FbType


def program_expr(ctx: PouContext, key: str) -> Expr | None:
    """The instance of the PROGRAM named ``key`` (upper case), None when it is none."""

    if key not in ctx.library.programs:
        return None
    fb = ctx.library.fb_types[key]
    return Expr(f"_rt_program({fb.py_name})", fb)


def program_variable(ctx: PouContext, prog: Expr, name: str, lvalue: bool,
                     where: Any) -> Expr | None:
    """``prog.name`` when ``prog`` is a PROGRAM's instance, None for any other value.

    Raises
    ------
    StSemanticError
        When the program has no such variable.
    """

    fb = prog.type
    if not isinstance(fb, FbType):
        return None
    variables = ctx.library.programs.get(fb.name.upper())
    if variables is None:
        return None
    v = variables.get(name.upper())
    if v is None:
        raise ctx.error(f"the PROGRAM {fb.name} has no variable {name!r}", where)
    readonly = ""
    if lvalue and v.kind is VarKind.CONSTANT:
        readonly = f"cannot assign to the constant {fb.name}.{v.name}"
    elif lvalue and v.kind is VarKind.OUTPUT:
        readonly = f"cannot assign to the output {v.name!r} of the PROGRAM {fb.name}"
    if v.const is not None:
        return Expr(repr(v.const), v.type, const=v.const, readonly=readonly)
    return Expr(f"{prog.code}.__dict__[{v.key!r}]", v.type, numpy=v.port,
                readonly=readonly)
