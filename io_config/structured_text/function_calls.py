"""Function calls in ST expressions: user FUNCTIONs and METHODs by their signature
(inputs by position or name, outputs and scalar in-outs stored right after the call),
``__QUERYINTERFACE``, the pointer and bound functions, then the standard functions."""

from __future__ import annotations

from typing import Any, Protocol

from blark import transform as tf

from io_config.structured_text.any_inputs import any_argument
from io_config.structured_text.checked_store_code import part_store_value, store_expression
from io_config.structured_text.interfaces import query_interface
from io_config.structured_text.library_namespaces import unqualified_call
from io_config.structured_text.methods import method_call
from io_config.structured_text.open_arrays import bound_call, open_argument
from io_config.structured_text.partial_access import PART_TYPES, read_code
from io_config.structured_text.pointer_code import pointer_call
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.standard_calls import StandardCalls
from io_config.structured_text.symbols import FunctionSig
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import BOOL, ArrayType, FbType, StructType, StType


class ArgumentCompiler(Protocol):
    """What a call needs of the expression compiler
    (:class:`~io_config.structured_text.expressions.ExpressionCompiler`): its
    expressions, values, locations and conversions, and its signature calls (a
    method's call goes through them)."""

    ctx: PouContext
    raw_references: bool

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def rvalue(self, node: Any) -> Expr: ...

    def lvalue(self, node: Any, instance: bool = False) -> Expr: ...

    def as_type(self, node: Any, target: StType, what: str = "assignment") -> str: ...

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str: ...

    def signature_call(self, sig: FunctionSig, node: Any) -> Expr: ...


class FunctionCalls:
    """Compiles the function calls of one POU's expressions."""

    def __init__(self, exprs: ArgumentCompiler, std: StandardCalls) -> None:
        self.exprs = exprs
        self.ctx = exprs.ctx
        self.std = std

    def call(self, node: Any) -> Expr:
        """A function call in an expression (user FUNCTION or standard function)."""
        if getattr(node, "dereferenced", False):
            raise self.ctx.error("^ after a call is not supported: store the result in "
                                 "a pointer variable first", node)
        node = unqualified_call(self.ctx, node)
        method = method_call(self.exprs, node)
        if method is not None:
            return method
        if not isinstance(node.name, tf.SimpleVariable):
            raise self.ctx.error(f"cannot call {node.name}: it is no METHOD or ACTION of an "
                                 "FB instance or interface", node)
        name = str(node.name.name)
        key = name.upper()
        var = self.ctx.scope.get(key)
        if var is not None and isinstance(var.type, FbType):
            raise self.ctx.error(f"the FB instance {name!r} is called as a statement, not "
                                 "in an expression", node)
        if key in self.ctx.library.broken:
            raise self.ctx.error(f"uses {name}, which does not compile", node)
        sig = self.ctx.library.functions.get(key)
        if sig is not None:
            return self.signature_call(sig, node)
        if key == "__QUERYINTERFACE":
            return self._query_interface(node)
        pointer = pointer_call(self.exprs, key, node) or bound_call(self.exprs, key, node)
        if pointer is not None:
            return pointer
        std = self.std.compile(key, node)
        if std is not None:
            return std
        if key in self.ctx.library.fb_types:
            raise self.ctx.error(f"{name!r} is a FUNCTION_BLOCK type: declare an instance "
                                 "and call it as a statement", node)
        raise self.ctx.error(f"unknown function {name!r}", node)

    def _query_interface(self, node: Any) -> Expr:
        """``__QUERYINTERFACE(itfSource, itfDest)`` (see
        :func:`~io_config.structured_text.interfaces.query_interface`)."""
        params = list(node.parameters)
        if len(params) != 2 or any(getattr(p, "name", None) is not None for p in params):
            raise self.ctx.error("__QUERYINTERFACE takes two arguments: the source "
                                 "interface and the destination interface variable", node)
        src = self.exprs.expr(params[0].value)
        dest = self.exprs.lvalue(params[1].value)
        tmp = self.ctx.temp()
        return query_interface(self.ctx, src, dest, store_part(dest, tmp), tmp, node)

    def signature_call(self, sig: FunctionSig, node: Any) -> Expr:
        """A call of the FUNCTION (or METHOD, ``py_name`` then bound to its instance)
        of signature ``sig``: ``py_name(ctx, inputs...)``, outputs and scalar in-outs
        stored right after it."""
        args: dict[str, str] = {}
        names = [n for n, _ in sig.inputs]
        types = dict(sig.inputs)
        back_types = dict(sig.copied_back)
        # Outputs and scalar in-outs: where they go, and whether inverted (NOT q => x).
        stores: dict[str, tuple[Expr, bool]] = {}
        # An argument without a name is the input at its own position in the list,
        # after named ones too (``Write(BufferPointer := ADR(b), n)``: n is the second).
        for positional, p in enumerate(node.parameters):
            if isinstance(p, tf.OutputParameterAssignment):
                pname = str(p.name.name).upper() if p.name is not None else ""
                if pname not in back_types or pname in types:
                    raise self.ctx.error(f"{sig.name} has no output "
                                         f"{str(getattr(p.name, 'name', ''))!r}", p)
                if p.value is not None:
                    stores[pname] = (self.exprs.lvalue(p.value), bool(p.inverted))
                continue
            if p.name is None:
                if positional >= len(names):
                    raise self.ctx.error(f"too many arguments for {sig.name} "
                                         f"(it takes {len(names)})", p)
                pname = names[positional]
                if pname in args:
                    raise self.ctx.error(f"argument {pname} of {sig.name} is given twice", p)
            else:
                pname = str(p.name.name).upper()
                if pname not in types:
                    raise self.ctx.error(f"{sig.name} has no input {str(p.name.name)!r}", p)
            if pname in sig.inouts and pname in back_types:
                # A scalar VAR_IN_OUT: passed in, and its final value stored back.
                target = self.exprs.lvalue(p.value)
                no_property(self.ctx, target, p)
                args[pname] = self.exprs.convert(location_value(target), types[pname], p,
                                           f"VAR_IN_OUT {pname}")
                stores[pname] = (target, False)
            elif pname in sig.inouts and isinstance(fb_type := types[pname], FbType):
                args[pname] = instance_argument(self.exprs, p.value, fb_type, pname)
            elif pname in sig.inouts and isinstance(open_t := types[pname], ArrayType) \
                    and open_t.open:
                args[pname] = open_argument(self.ctx, self.exprs.expr(p.value), open_t, pname, p)
            elif pname in sig.inouts:
                e = self.exprs.expr(p.value)
                args[pname] = e.code
            elif isinstance(generic := types[pname], StructType) and generic.generic:
                args[pname] = any_argument(self.exprs, p.value, generic, pname)
            else:
                args[pname] = self.exprs.as_type(p.value, types[pname], f"argument {pname}")
        for pname in names:
            if pname not in args:
                if pname in sig.defaults:
                    args[pname] = sig.defaults[pname]
                else:
                    raise self.ctx.error(f"missing argument {pname} of {sig.name}", node)
        joined = ", ".join(["ctx", *(args[n] for n in names)])
        result_t = BOOL if sig.result is None else sig.result
        if not sig.copied_back:
            return Expr(f"{sig.py_name}({joined})", result_t)
        # (t := f(...)), (q := t[1]), ..., t[0]: the outputs are stored right after the
        # call, before the rest of the expression reads them.
        tmp = self.ctx.temp()
        parts = [f"({tmp} := {sig.py_name}({joined}))"]
        for k, (pname, t) in enumerate(sig.copied_back, start=1):
            if pname not in stores:
                continue
            dest, inverted = stores[pname]
            value = self.exprs.convert(Expr(f"{tmp}[{k}]", t), dest.type, node, f"output {pname}")
            if inverted:
                value = f"(not {value})"
            parts.append(store_part(dest, value))
        parts.append(f"{tmp}[0]")
        return Expr(f"({', '.join(parts)})[-1]", result_t)



def instance_argument(exprs: ArgumentCompiler, node: Any, fb: FbType, name: str) -> str:
    """The code of an FB instance passed to the VAR_IN_OUT ``name`` of type ``fb``: an
    instance of ``fb`` or of a block that extends it (its overrides then run).

    Raises
    ------
    StSemanticError
        For anything else.
    """
    e = exprs.expr(node)
    if not (isinstance(e.type, FbType) and e.type.derives_from(fb.name.upper())):
        raise exprs.ctx.error(f"type mismatch for VAR_IN_OUT {name}: expected an instance "
                              f"of {fb.name} (or of a block that EXTENDS it), found "
                              f"{e.type}", node)
    return e.code


def no_property(ctx: PouContext, target: Expr, where: Any) -> None:
    """Refuse a PROPERTY passed to a VAR_IN_OUT (it is no variable: there is nothing
    to refer to).

    Raises
    ------
    StSemanticError
        When ``target`` is a property.
    """
    if target.setter:
        raise ctx.error("a PROPERTY cannot be passed to a VAR_IN_OUT: it is no variable",
                        where)


def store_part(dest: Expr, value: str) -> str:
    """An expression that stores ``value`` (of the type of ``dest``) in ``dest``: as
    :func:`~io_config.structured_text.statements.store_code` does, in place for an
    array or a struct (the block's state holds the object)."""
    if dest.deref:  # p^ (a bit of it: read, modify, write)
        if dest.part is not None:
            value = part_store_value(dest.code, dest.part, value)
        return f"_rt_store({dest.deref}, {value})"
    if dest.setter:
        return f"{dest.setter}(ctx, {value})"
    if dest.part is not None:
        return store_expression(dest.code, part_store_value(dest.code, dest.part, value))
    if isinstance(dest.type, ArrayType):
        if dest.numpy or (dest.var is not None and dest.var.port):
            return f"_rt_store_item({dest.code}, Ellipsis, {value})"
        return f"_rt_store_item({dest.code}, slice(None), _copy.deepcopy({value})[:])"
    if isinstance(dest.type, StructType):
        return f"{dest.code}.assign({value})"
    return store_expression(dest.code, value)


def location_value(target: Expr) -> Expr:
    """The value an l-value holds (for a bit ``x.n`` or a part ``x.%B1``, the part, not
    ``x``)."""
    part = target.part
    if part is None:
        return target
    return Expr(read_code(target.code, part.offset, part.width), PART_TYPES[part.width])
