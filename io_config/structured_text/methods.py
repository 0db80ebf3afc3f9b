"""METHODs of a FUNCTION_BLOCK (IEC 61131-3 3rd edition 6.6.5, as TwinCAT has them).

A METHOD follows its FUNCTION_BLOCK (or PROGRAM) in the source, as TwinCAT's ST export
and blark write it, or names its owner, ``METHOD FB_Motor.Start``. It becomes a Python
method ``m_NAME(self, ctx, inputs...)`` of the block's class, called like a FUNCTION:
its VAR_INPUTs and VAR_IN_OUTs are the arguments (in declaration order, unassigned
inputs at their initial values), it returns ``(result, *outputs, *scalar in-outs)``
when it has outputs to copy back and the bare result otherwise. Its ``VAR`` and
``VAR_TEMP`` start at their initial values on every call; ``VAR_INST`` lives in the
instance (``_vi_OWNER_METHOD_NAME``) and keeps its value between calls. An ACTION is
a method without variables.

The method sees the variables of its block (not the block's VAR_TEMP) as the block's
body does; its own declarations hide them, ``THIS^.name`` still reaches them. A body
that may run code of its own instance (it calls ``M()``, names ``THIS^``, or, in a
block with methods or properties, calls anything, which might call back through an
interface) reads and writes the instance's variables in place instead of in Python
locals, so that what the other code changes is what the body sees next.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection
from dataclasses import dataclass
from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text.interfaces import instance_code, owner_name
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import FunctionSig, MethodSig, VarInfo, VarKind
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import FbType, InterfaceType, PointerType

#: The Python name of the instance in a block's ``call`` and in its methods.
THIS_CODE = "self"

#: Access specifiers, strongest last (blark's flags -> the ST keyword).
_ACCESS = ("PUBLIC", "INTERNAL", "PROTECTED", "PRIVATE")


@dataclass
class MethodNode:
    """One parsed METHOD and the POU it belongs to (``owner``, upper case)."""

    node: Any
    file: str
    owner: str
    name: str


@dataclass
class ActionNode:
    """An ``ACTION`` as a method without variables, arguments or result: it runs on
    the variables of its block (``fb.A();``, ``A();`` inside the block)."""

    name: Any
    body: Any
    meta: Any = None
    declarations: list[Any] = dataclasses.field(default_factory=list)
    return_type: Any = None
    access: Any = None


def action_node(node: Any) -> ActionNode:
    """The method form of blark's ``ACTION`` node."""
    return ActionNode(node.name, node.body, node.meta)


def access_of(node: Any) -> str:
    """The access specifier of a METHOD (or PROPERTY) node: ``PUBLIC`` by default."""
    flags = getattr(node, "access", None)
    found = "PUBLIC"
    if flags is not None:
        for name in _ACCESS:
            if flags & getattr(tf.AccessSpecifier, name.lower()):
                found = name
    return found


def method_name(node: Any) -> tuple[str, str]:
    """(owner, name) of ``METHOD name`` or ``METHOD Owner.name``; owner '' when not
    written."""
    text = str(node.name)
    owner, _, name = text.rpartition(".")
    return owner, name


# -- the body of a method ---------------------------------------------------------


def calls_this(body: Any, methods: dict[str, MethodSig],
               properties: Collection[str] = (), any_call: bool = False) -> bool:
    """Whether ``body`` may run code of its own instance while it runs: it calls a
    method of its instance, names one of its properties or ``THIS^`` / ``SUPER^``, or
    (``any_call``: the block has methods or properties, which another instance may
    call back through an interface) calls anything. Then the instance's variables are
    read and written in place."""
    found = False

    def visit(node: Any) -> None:
        nonlocal found
        if found or node is None or isinstance(node, (str, int, float, bool)):
            return
        if isinstance(node, list):
            for item in node:
                visit(item)
            return
        if isinstance(node, tf.FunctionCall) and (any_call or (isinstance(
                node.name, tf.SimpleVariable) and str(node.name.name).upper() in methods)):
            found = True  # M(...): a method of the instance itself; or any call
            return
        if isinstance(node, tf.SimpleVariable):
            key = str(node.name).upper()
            found = (bool(node.dereferenced) and key in ("THIS", "SUPER")) or \
                key in properties
            return
        if dataclasses.is_dataclass(node):
            for f in dataclasses.fields(node):
                if f.name != "meta":
                    visit(getattr(node, f.name))

    visit(body)
    return found


def in_place(variables: list[VarInfo]) -> None:
    """Make the instance's variables be read and written in ``_d`` (the instance's
    ``__dict__``), not in Python locals (a body that calls its own methods)."""
    for v in variables:
        if v.kind not in (VarKind.TEMP, VarKind.CONSTANT) and v.const is None and v.key:
            v.local = f"_d[{v.key!r}]"


def is_in_place(v: VarInfo) -> bool:
    """Whether ``v`` is read and written in the instance's ``__dict__`` directly."""
    return v.local.startswith("_d[")


# -- calls ----------------------------------------------------------------------


class CallCompiler(Protocol):
    """What a method call needs of the expression compiler
    (:class:`~io_config.structured_text.expressions.ExpressionCompiler`)."""

    ctx: PouContext

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def signature_call(self, sig: FunctionSig, node: Any) -> Expr: ...


def method_call(exprs: CallCompiler, node: Any) -> Expr | None:
    """A call ``inst.M(...)``, ``THIS^.M(...)`` or (inside the block) ``M(...)``; None
    when ``node`` calls no method.

    Raises
    ------
    StSemanticError
        For a method the instance does not have, one its access forbids here, or bad
        arguments.
    """
    ctx = exprs.ctx
    name = node.name
    lib = ctx.library
    if isinstance(name, tf.SimpleVariable):
        key = str(name.name).upper()
        this = ctx.this
        if name.dereferenced or this is None or key in ctx.scope:
            return None
        sig = lib.methods.get(this.name.upper(), {}).get(key)
        if sig is None:
            return None
        inst = Expr(THIS_CODE, this)
    elif isinstance(name, tf.MultiElementVariable) and isinstance(
            name.elements[-1], tf.FieldSelector) and not name.elements[-1].dereferenced:
        elements = list(name.elements)
        if len(elements) == 1 and str(name.name.name).upper() in lib.gvls and \
                str(name.name.name).upper() not in ctx.scope:
            return None  # ``GVL.fb(...)``: an instance of the GVL called, no method
        prefix: Any = name.name if len(elements) == 1 else tf.MultiElementVariable(
            name=name.name, dereferenced=False, elements=elements[:-1], meta=name.meta)
        inst = exprs.expr(prefix)  # (an unknown name is reported as such)
        if not isinstance(inst.type, (FbType, InterfaceType)):
            return None
        mname = str(getattr(elements[-1].field, "name", elements[-1].field))
        sig = lib.methods.get(inst.type.name.upper(), {}).get(mname.upper())
        if sig is None:
            raise ctx.error(f"{inst.type.name} has no METHOD or ACTION {mname!r}", node)
    else:
        return None
    check_access(ctx, sig, node)
    if sig.abstract and inst.code.startswith("super("):
        raise ctx.error(f"SUPER^.{sig.name}: the METHOD "
                        f"{owner_name(ctx.library, sig.owner)}.{sig.name} is ABSTRACT, "
                        "it has no body to call", node)
    bound = f"{instance_code(inst)}.{sig.attr}"  # an interface: its instance's method
    return exprs.signature_call(dataclasses.replace(sig, py_name=bound), node)


def check_access(ctx: PouContext, sig: MethodSig, where: Any, what: str = "METHOD"
                 ) -> None:
    """Refuse a call of a PRIVATE or PROTECTED method (or property accessor, ``what``)
    from outside its block.

    Raises
    ------
    StSemanticError
        Naming the method, its access and where it may be called from.
    """
    inside = ctx.this is not None and (ctx.this.name.upper() == sig.owner or (
        sig.access == "PROTECTED" and ctx.this.derives_from(sig.owner)))
    if sig.access in ("PRIVATE", "PROTECTED") and not inside:
        owner = owner_name(ctx.library, sig.owner)
        raise ctx.error(f"the {what} {owner}.{sig.name} is {sig.access}: it can only be "
                        f"called inside {owner}" + (" and the blocks that extend it" if
                                                    sig.access == "PROTECTED" else ""),
                        where)


def this_member(ctx: PouContext, e: Expr, fname: str, where: Any) -> Expr | None:
    """``THIS^.name`` (``e`` is :func:`is_this`): a variable of the block itself (any,
    not only its ports); None when the plain ``name`` means the same variable.

    Raises
    ------
    StSemanticError
        When the block has no such variable.
    """
    assert ctx.this is not None
    key = fname.upper()
    v = ctx.this_vars.get(key)
    if v is None:
        raise ctx.error(f"{ctx.this.name} has no variable {fname!r}", where)
    own = ctx.scope.get(key)
    if own is v:
        return None  # the plain name: the caller resolves it as a name
    # Hidden by a method variable of the same name: the instance's, in place.
    readonly = f"cannot assign to the constant {v.name!r}" if v.kind is \
        VarKind.CONSTANT else ""
    if v.const is not None:
        return Expr(repr(v.const), v.type, const=v.const, var=v)
    return Expr(f"_d[{v.key!r}]", v.type, var=dataclasses.replace(
        v, local=f"_d[{v.key!r}]"), readonly=readonly)


def is_this(ctx: PouContext, e: Expr) -> bool:
    """Whether ``e`` is ``THIS^`` of the block being compiled."""
    return e.code == THIS_CODE and ctx.this is not None and e.type is ctx.this


def this_expr(ctx: PouContext, node: Any) -> Expr | None:
    """``THIS^`` in a FUNCTION_BLOCK or its methods, and ``THIS``, the pointer to the
    instance (``suites[n] := THIS;``); None elsewhere."""
    if ctx.this is None or str(node.name).upper() != "THIS" or "THIS" in ctx.scope:
        return None
    if not node.dereferenced:
        from io_config.structured_text.pointer_code import spec_code
        return Expr(f"_rt_adr({THIS_CODE}, None, 2, {spec_code(ctx.this)})",
                    PointerType(ctx.this))
    return Expr(THIS_CODE, ctx.this)
