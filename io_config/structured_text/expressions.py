"""Compile ST expressions to Python expressions with their IEC result type.

Every operator result is parenthesised, so Python's own precedence never applies: the
order is the parser's tree, which follows IEC 61131-3 (unary, **, * / MOD, + -,
< > <= >=, = <>, AND, XOR, OR). Integer intermediates are computed in 64 bits as TwinCAT
does (see :mod:`~io_config.structured_text.int_ranges`) and narrowed to a type on a
store, a typed input or a conversion; REAL results are rounded to float32 after each
operation.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import lark
from blark import transform as tf

from io_config.structured_text import characters
from io_config.structured_text import int_ranges as ir
from io_config.structured_text.any_inputs import SYSTEM_NAMESPACES, any_argument
from io_config.structured_text.checked_store_code import (
    checked_store,
    part_store_value,
    store_expression,
)
from io_config.structured_text.construct_names import describe, unknown_name, unsupported
from io_config.structured_text.conversion_code import (
    convert_code,
    same_family,
    wrap_code,
)
from io_config.structured_text.enum_values import enum_operand, enum_source
from io_config.structured_text.grammar_nodes import PartialAccess
from io_config.structured_text.inheritance import super_expr
from io_config.structured_text.interfaces import (
    interface_compare,
    interface_value,
    query_interface,
)
from io_config.structured_text.literals import literal
from io_config.structured_text.methods import is_this, method_call, this_expr, this_member
from io_config.structured_text.open_arrays import bound_call, open_argument, open_index
from io_config.structured_text.partial_access import PART_TYPES, PartSelect, read_code
from io_config.structured_text.pointer_code import (
    deref,
    pointer_arith,
    pointer_call,
    pointer_compare,
    pointer_index,
    pointer_value,
    union_member,
)
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.program_access import program_expr, program_variable
from io_config.structured_text.properties import (
    after_property,
    property_expr,
    this_property,
)
from io_config.structured_text.standard_calls import StandardCalls
from io_config.structured_text.symbols import FunctionSig, VarKind, py_field
from io_config.structured_text.typed_expr import (
    CONSTANT_NAMES,
    Expr,
    int_result,
    narrowed,
    real_result,
    register_const,
    register_result,
)
from io_config.structured_text.types import (
    ANY_INT,
    BOOL,
    TIME,
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    InterfaceType,
    PointerType,
    StructType,
    StType,
    is_scalar,
)

_ARITH = {"+": "+", "-": "-", "*": "*", "/": "/"}
_COMPARE = {"=": "==", "<>": "!=", "<": "<", ">": ">", "<=": "<=", ">=": ">="}


class ExpressionCompiler:
    """Compiles expressions of one POU (see :class:`PouContext`)."""

    def __init__(self, ctx: PouContext) -> None:
        self.ctx = ctx
        self.std = StandardCalls(self)
        #: A REFERENCE TO variable is read as itself, not as its target (``REF=``,
        #: ``__ISVALIDREF``).
        self.raw_references = False

    # -- entry points -------------------------------------------------------------

    def rvalue(self, node: Any) -> Expr:
        """An expression as a value."""
        e = self.expr(node)
        if isinstance(e.type, FbType):
            raise self.ctx.error(f"expected a value, found the FB instance {shown(e, node)}",
                                 node)
        if e.numpy and is_scalar(e.type):
            e = Expr(_scalar_of_numpy(e.code, e.type), e.type)
        if isinstance(e.type, Elementary) and e.type.subrange is not None:
            # A subrange's value is of its base type: what an operation on it makes, or
            # the common type of MUX(x, ...), must not inherit its bounds.
            e = dataclasses.replace(e, type=dataclasses.replace(e.type, subrange=None))
        return e

    def as_type(self, node: Any, target: StType, what: str = "assignment") -> str:
        """An expression converted to ``target`` (implicit IEC conversion).

        Raises
        ------
        StSemanticError
            For a type mismatch.
        """
        if isinstance(target, InterfaceType):  # an instance, not a value, may go there
            return interface_value(self.ctx, self.expr(node), target, node)
        e = self.rvalue(node)
        return self.convert(e, target, node, what)

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str:
        """``e`` converted to ``target``, or a type-mismatch error."""
        if isinstance(target, InterfaceType):
            return interface_value(self.ctx, e, target, node)
        if isinstance(target, PointerType):
            return pointer_value(self, e, target, node)
        if isinstance(e.type, PointerType):
            raise self.ctx.error(f"type mismatch in {what}: expected {target}, found "
                                 f"{e.type}", node)
        if (isinstance(target, Elementary) and target.is_bool and e.const in (0, 1)
                and isinstance(e.type, Elementary) and e.type.name == "ANY_INT"):
            return repr(bool(e.const))  # CODESYS and TwinCAT take 0 and 1 for BOOL
        e = enum_source(self.ctx, e, target, node, what)
        fitted = characters.constant_as(e.const, e.type, target)
        if fitted is not None:
            return repr(fitted)
        if not same_family(e.type, target):
            raise self.ctx.error(f"type mismatch in {what}: expected {target}, found {e.type}",
                                 node)
        code = convert_code(e.code, e.type, target, e.const, e.int_range())
        return checked_store(code, target, e.const, e.int_range(), node)

    def condition(self, node: Any, what: str) -> str:
        """A BOOL expression (IF, WHILE, ...)."""
        e = self.rvalue(node)
        if not (isinstance(e.type, Elementary) and e.type.is_bool):
            raise self.ctx.error(f"type mismatch: {what} must be BOOL, found {e.type}", node)
        return e.code

    def lvalue(self, node: Any, instance: bool = False) -> Expr:
        """An assignable location; marks a scalar variable as assigned. ``instance``:
        an FB instance is one too (the target of ``a := b``, which copies ``b``).

        Raises
        ------
        StSemanticError
            For an input, a constant, an instance's output or an expression.
        """
        if not isinstance(node, (tf.SimpleVariable, tf.MultiElementVariable)):
            raise self.ctx.error(f"cannot assign to {describe(node)}: expected a variable",
                                 node)
        e = self.expr(node, lvalue=True)
        if e.readonly:
            raise self.ctx.error(e.readonly, node)
        if isinstance(e.type, FbType) and not instance:
            raise self.ctx.error(f"cannot assign to the FB instance {shown(e, node)}", node)
        return e

    # -- dispatch ----------------------------------------------------------------

    def expr(self, node: Any, lvalue: bool = False) -> Expr:
        """An expression as it is: a value, an FB instance or an array, not yet checked
        to be a value (:meth:`rvalue`) or a location (:meth:`lvalue`)."""
        lit = None
        try:
            lit = literal(node)
        except ValueError as err:
            raise self.ctx.error(f"bad literal: {err}", node) from None
        if lit is not None:
            value, t = lit
            return Expr(repr(value), t, const=value)
        if isinstance(node, tf.ParenthesizedExpression):
            return self.expr(node.expr)
        if isinstance(node, tf.SimpleVariable):
            return self._name(node, lvalue)
        if isinstance(node, tf.MultiElementVariable):
            return self._multi(node, lvalue)
        if isinstance(node, tf.UnaryOperation):
            return self._unary(node)
        if isinstance(node, tf.BinaryOperation):
            return self._binary(node)
        if isinstance(node, tf.FunctionCall):
            return self.call(node)
        if isinstance(node, tf.BracketedExpression):
            return self.expr(node.expression)
        if isinstance(node, tf.EnumeratedValue):
            return self._enum_value(node)
        raise self.ctx.error(unsupported(node, "in expressions"), node)

    # -- names -----------------------------------------------------------------

    def _name(self, node: Any, lvalue: bool) -> Expr:
        name = str(node.name)
        key = name.upper()
        this = this_expr(self.ctx, node) or super_expr(self.ctx, node)
        if this is not None:
            return this
        if node.dereferenced:
            return deref(self.ctx, self._name(dataclasses.replace(node, dereferenced=False),
                                              False), node)
        e = self._variable(node, name, key, lvalue)
        if (isinstance(e.type, PointerType) and e.type.reference
                and not self.raw_references):
            return deref(self.ctx, e, node)  # a reference is read and written as its target
        return e

    def _variable(self, node: Any, name: str, key: str, lvalue: bool) -> Expr:
        var = self.ctx.scope.get(key)
        if var is not None:
            if var.const is not None and not lvalue:
                return Expr(repr(var.const), var.type, const=var.const, var=var)
            self.ctx.used.add(key)
            readonly = ""
            if lvalue:
                # A VAR_INPUT may be assigned in its own body, as TwinCAT allows: the
                # instance's input changes (the caller's next call sets it again).
                if var.kind is VarKind.CONSTANT:
                    readonly = f"cannot assign to the constant {var.name!r}"
                elif is_scalar(var.type):
                    self.ctx.assigned.add(key)
            return Expr(var.local, var.type, numpy=False, var=var, readonly=readonly)
        prop = this_property(self.ctx, name, lvalue, node)
        if prop is not None:
            return prop
        glob = self.ctx.library.globals.get(key)
        if glob is not None:
            readonly = ""
            if lvalue and glob.kind is VarKind.CONSTANT:
                readonly = f"cannot assign to the constant {glob.name!r}"
            return Expr(glob.local, glob.type, var=glob, readonly=readonly)
        const = self.ctx.library.constants.get(key)
        if const is not None:
            if lvalue:
                raise self.ctx.error(f"cannot assign to the constant {name!r}", node)
            t, value = const
            return Expr(repr(value), t, const=value)
        for enum in self.ctx.local_enums:
            if key in enum.values:
                return Expr(repr(enum.values[key]), enum, const=enum.values[key])
        ev = self.ctx.library.enum_value(key)
        if ev is not None:
            return Expr(repr(ev[1]), ev[0], const=ev[1])
        prog = program_expr(self.ctx, key)
        if prog is not None:
            return prog
        if "." in name and all(name.split(".")):
            # One dotted token (a CASE label ``E.Value``, ``GVL.x``): its parts.
            first, *rest = name.split(".")
            return self._multi(tf.MultiElementVariable(
                name=tf.SimpleVariable(name=lark.Token("IDENTIFIER", first),
                                       dereferenced=False, meta=node.meta),
                dereferenced=False, elements=[tf.FieldSelector(
                    field=tf.SimpleVariable(name=lark.Token("IDENTIFIER", part),
                                            dereferenced=False, meta=node.meta),
                    dereferenced=False, meta=node.meta) for part in rest],
                meta=node.meta), lvalue)
        raise self.ctx.error(unknown_name(self.ctx.library, name), node)

    def _enum_value(self, node: Any) -> Expr:
        name = str(node.name)
        if node.type_name is None:
            return self._name(tf.SimpleVariable(name=node.name, dereferenced=False), False)
        etype = self.ctx.library.types.get(str(node.type_name).upper())
        if not isinstance(etype, EnumType):
            raise self.ctx.error(f"unknown enumeration type {str(node.type_name)!r}", node)
        if name.upper() not in etype.values:
            raise self.ctx.error(f"{etype.name} has no value {name!r}", node)
        value = etype.values[name.upper()]
        return Expr(repr(value), etype, const=value)

    def _multi(self, node: Any, lvalue: bool) -> Expr:
        local = unqualified(self.ctx, node)
        if local is not node:
            return self.expr(local, lvalue)
        base_name = str(node.name.name).upper()
        elements = list(node.elements)
        gvl = self._gvl_member(node, base_name, elements, lvalue)
        if gvl is not None:
            e, elements = gvl
            return self._selected(e, elements, lvalue)
        if (base_name in SYSTEM_NAMESPACES and base_name not in self.ctx.scope and elements
                and isinstance(elements[0], tf.FieldSelector)):
            # __SYSTEM.TYPE_CLASS.TYPE_INT, IBaseLibrary.TypeClass.TYPE_INT
            base_name = f"{base_name}.{str(elements[0].field.name).upper()}"
            elements = elements[1:]
            if base_name not in self.ctx.library.types:
                raise self.ctx.error(f"unknown system name {base_name}", node)
        etype = self.ctx.library.types.get(base_name)
        if (isinstance(etype, EnumType) and base_name not in self.ctx.scope and elements
                and isinstance(elements[0], tf.FieldSelector)):
            vname = str(elements[0].field.name).upper()
            if vname not in etype.values:
                raise self.ctx.error(f"{etype.name} has no value {vname!r}", node)
            if len(elements) > 1:
                raise self.ctx.error("unexpected selector after an enumeration value", node)
            value = etype.values[vname]
            return Expr(repr(value), etype, const=value)
        e = self._name(node.name, lvalue=False)
        if lvalue and base_name not in self.ctx.scope:
            # ``P.x := v`` of a property P of the block: a selection from a copy.
            e = this_property(self.ctx, str(node.name.name), True, node) or e
        if lvalue and e.var is not None and not e.readonly and e.var.kind is VarKind.CONSTANT:
            e.readonly = f"cannot assign to the constant {e.var.name!r}"
        if e.const is not None and not isinstance(e.type, (ArrayType, StructType)):
            raise self.ctx.error(f"{base_name!r} is a constant, it has no elements", node)
        return self._selected(e, elements, lvalue)

    def _gvl_member(self, node: Any, base_name: str, elements: list[Any], lvalue: bool
                    ) -> tuple[Expr, list[Any]] | None:
        """``GVL.name...``: the variable ``name`` of the global variable list ``GVL``
        and the selectors after it; None when ``base_name`` names no GVL (or a
        variable of the POU hides it)."""
        if (base_name in self.ctx.scope or base_name not in self.ctx.library.gvls
                or not elements or not isinstance(elements[0], tf.FieldSelector)):
            return None
        field = str(elements[0].field.name)
        key = self.ctx.library.gvl_key(base_name, field)
        if key is None:
            raise self.ctx.error(f"the GVL {node.name.name} has no variable {field!r}", node)
        var = dataclasses.replace(elements[0].field, dereferenced=False)
        e = self._variable(var, field, key, lvalue and len(elements) == 1)
        if elements[0].field.dereferenced or elements[0].dereferenced:
            e = deref(self.ctx, e, node)
        return e, elements[1:]

    def _selected(self, e: Expr, elements: list[Any], lvalue: bool) -> Expr:
        """``e`` followed by the subscripts, field and bit selectors ``elements``."""
        for el in elements:
            from_property = bool(e.setter)
            if from_property:
                e = dataclasses.replace(e, setter="", readonly="")
            before = False
            if isinstance(el, tf.SubscriptList):
                e = self._subscript(e, el)
            elif isinstance(el, tf.FieldSelector):
                if el.dereferenced and isinstance(e.type, PointerType) and \
                        not e.type.reference:
                    # blark reads ``p^.x[1]`` with the ``^`` on the ``.x``: before it.
                    e, before = deref(self.ctx, e, el), True
                e = self._field(e, el, lvalue)
            elif isinstance(el, PartialAccess):
                e = self._part(e, el.index * el.width.value, el.width.value, el, lvalue)
            else:
                raise self.ctx.error(unsupported(el, "after a variable"), el)
            if from_property and lvalue:
                e = after_property(e)
            if isinstance(e.type, PointerType) and (
                    (getattr(el, "dereferenced", False) and not before)
                    or getattr(getattr(el, "field", None), "dereferenced", False)
                    or (e.type.reference and not self.raw_references)):
                e = deref(self.ctx, e, el)
        return e

    def _subscript(self, e: Expr, el: Any) -> Expr:
        t = e.type
        if isinstance(t, PointerType) and not t.reference:
            return pointer_index(self, e, el)
        if not isinstance(t, ArrayType):
            raise self.ctx.error(f"cannot index {shown(e)} of type {t}: not an array", el)
        subs = list(el.subscripts)
        if len(subs) > len(t.bounds):
            raise self.ctx.error(f"too many subscripts for {t}", el)
        code = e.code
        element_of = None
        for k, (sub, (lo, hi)) in enumerate(zip(subs, t.bounds, strict=False)):
            row = code
            idx = self.rvalue(sub)
            if not (isinstance(idx.type, Elementary) and idx.type.is_int) and not isinstance(
                    idx.type, EnumType):
                raise self.ctx.error(f"type mismatch: array index must be an integer, "
                                     f"found {idx.type}", sub)
            if t.open:
                index = open_index(e, k, idx.code)
            elif idx.const is not None:
                if not lo <= idx.const <= hi:
                    raise self.ctx.error(f"index {idx.const} outside the bounds "
                                         f"[{lo}..{hi}]", sub)
                index = f"{idx.const - lo}"
            elif idx.code.isidentifier():
                off = f"{idx.code} - {lo}" if lo else idx.code
                index = (f"({off}) if {lo} <= {idx.code} <= {hi} "
                         f"else _rt_oob({idx.code}, {lo}, {hi})")
            else:
                index = f"_rt_index({idx.code}, {lo}, {hi})"
            code = f"{row}[{index}]"
            element_of = (row, index, ArrayType(t.elem, t.bounds[k:]))
        if t.open and len(subs) != len(t.bounds):
            raise self.ctx.error(f"{t} needs {len(t.bounds)} subscripts", el)
        rest = t.bounds[len(subs):]
        new_t: StType = ArrayType(t.elem, rest) if rest else t.elem
        return Expr(code, new_t, numpy=e.numpy or bool(e.var is not None and e.var.port),
                    var=e.var, readonly=e.readonly, element_of=element_of)

    def _field(self, e: Expr, el: Any, lvalue: bool) -> Expr:
        fname = str(getattr(el.field, "name", el.field))
        t = e.type
        if fname.isdigit() and isinstance(t, Elementary) and t.is_int:
            return self._part(e, int(fname), 1, el, lvalue)
        if isinstance(t, StructType):
            f = t.fields.get(fname.upper())
            if f is None:
                raise self.ctx.error(f"{t.name} has no field {fname!r}", el)
            if t.union:  # a member: the union's bytes read as its type
                return union_member(self.ctx, e, f[1], el)
            return Expr(f"{e.code}.{py_field(fname)}", f[1], var=e.var, readonly=e.readonly)
        if isinstance(t, (FbType, InterfaceType)):
            prop = property_expr(self.ctx, e, fname, lvalue, el)
            if prop is not None:
                return prop
        if isinstance(t, InterfaceType):
            raise self.ctx.error(f"{t.name} has no PROPERTY {fname!r} (an interface has "
                                 "methods and properties only)", el)
        if isinstance(t, FbType) and is_this(self.ctx, e):
            member = this_member(self.ctx, e, fname, el)
            return member if member is not None else self._name(el.field, lvalue)
        prog_var = program_variable(self.ctx, e, fname, lvalue, el)
        if prog_var is not None:
            return prog_var
        if isinstance(t, FbType):
            port = t.ports.get(fname.upper())
            if port is None:
                return self._instance_local(e, t, fname, lvalue, el)
            readonly = ""
            if lvalue and port.kind == "output":
                readonly = f"cannot assign to the output {port.name!r} of an instance"
            return Expr(f"{e.code}.__dict__[{port.name!r}]", port.type,
                        numpy=isinstance(port.type, ArrayType), var=e.var, readonly=readonly)
        raise self.ctx.error(f"{shown(e)} of type {t} has no field {fname!r}", el)

    def _instance_local(self, e: Expr, t: FbType, fname: str, lvalue: bool,
                        el: Any) -> Expr:
        """``fb.local``: a VAR of another instance, which TwinCAT lets code outside the
        block read, never write (Beckhoff Infosys, "Local Variables - VAR")."""
        block: FbType | None = t
        while block is not None:
            v = self.ctx.library.locals_of.get(block.name.upper(), {}).get(fname.upper())
            if v is not None:
                break
            block = block.base
        if v is None or block is None:
            raise self.ctx.error(f"{t.name} has no input or output {fname!r}", el)
        if lvalue:
            raise self.ctx.error(f"cannot assign to {fname!r} of an instance of {t.name}: "
                                 "its local variables can be read from outside, not written",
                                 el)
        if v.const is not None:
            return Expr(repr(v.const), v.type, const=v.const)
        return Expr(f"{e.code}.__dict__[{v.key!r}]", v.type, var=e.var,
                    readonly=f"cannot assign to {fname!r} of an instance of {t.name}")

    def _part(self, e: Expr, offset: int, width: int, el: Any, lvalue: bool) -> Expr:
        """Bits ``offset .. offset + width - 1`` of the integer ``e`` (``x.3``, ``x.%B1``):
        a BOOL or a bit string; as an l-value, a part of the variable to write."""
        t = e.type
        if not (isinstance(t, Elementary) and t.is_int) or t.name == "ANY_INT":
            raise self.ctx.error(f"{el} needs an integer or bit-string variable, found {t}",
                                 el)
        if offset + width > t.bits:
            what = str(el).lstrip(".") if isinstance(el, PartialAccess) else f"bit {offset}"
            raise self.ctx.error(f"{what} is outside {t} ({t.bits} bits)", el)
        part_t = PART_TYPES[width]
        if not lvalue:
            code = f"int({e.code})" if e.numpy else e.code
            return Expr(read_code(code, offset, width), part_t)
        if e.part is not None:  # w.%B1.3: bit 3 of the byte, bit 11 of w
            return Expr(e.code, part_t, var=e.var, readonly=e.readonly,
                        part=e.part.within(offset, width), deref=e.deref)
        if e.var is not None and is_scalar(e.var.type) and e.code == e.var.local:
            # x.n := ... writes x: it must be written back after the call.
            self.ctx.assigned.add(e.var.name.upper())
        return Expr(e.code, part_t, var=e.var, readonly=e.readonly,
                    part=PartSelect(offset, width, t), deref=e.deref)

    # -- operators -------------------------------------------------------------

    def _unary(self, node: Any) -> Expr:
        return self.unary(str(node.op).upper(), self.rvalue(node.expr), node)

    def unary(self, op: str, e: Expr, node: Any) -> Expr:
        """``NOT e``, ``-e`` or ``+e`` (also the function ``NOT(e)``)."""
        e = enum_operand(self.ctx, e, node)
        t = e.type
        if op == "NOT":
            if isinstance(t, Elementary) and t.is_bool:
                return Expr(f"(not {e.code})", BOOL,
                            const=None if e.const is None else not e.const)
            if isinstance(t, Elementary) and t.is_int:
                # A bit-string operation: at the width of the operand's type.
                e = narrowed(e)
                if t.signed:
                    code = f"(~{e.code})"
                    return Expr(code, t, const=None if e.const is None else ~e.const)
                mask = (1 << t.bits) - 1
                return Expr(f"({e.code} ^ {mask})", t,
                            const=None if e.const is None else e.const ^ mask)
            raise self.ctx.error(f"type mismatch: NOT needs BOOL or a bit string, found {t}",
                                 node)
        if not (isinstance(t, Elementary) and (t.is_numeric or t.is_time)):
            raise self.ctx.error(f"type mismatch: unary {op} needs a number, found {t}", node)
        if op == "+":
            return e
        if t.is_int:
            if e.const is not None:
                return register_const(-int(e.const), t)
            return register_result(f"(-{e.code})", t, ir.neg(e.int_range()))
        if e.const is not None:
            return Expr(repr(-e.const), t, const=-e.const)
        return Expr(f"(-{e.code})", t)

    def _binary(self, node: Any) -> Expr:
        op = str(node.op).upper()
        a = self.rvalue(node.left)
        b = self.rvalue(node.right)
        if op in _COMPARE:
            return self.compare(op, a, b, node)
        a, b = enum_operand(self.ctx, a, node), enum_operand(self.ctx, b, node)
        if op in ("AND", "OR", "XOR", "AND_THEN", "OR_ELSE", "&"):
            return self.logic(op, a, b, node)
        if op in _ARITH or op == "MOD":
            return self.arith(op, a, b, node)
        if op == "**":
            return self.std.expt(a, b, node)  # the operator of EXPT
        raise self.ctx.error(f"operator {op} is not supported", node)

    def logic(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a AND b``, ``OR``, ``XOR``, ``AND_THEN``, ``OR_ELSE``, ``&`` (also the
        functions ``AND(a, b, ...)``, ...)."""
        ta, tb = a.type, b.type
        both_bool = isinstance(ta, Elementary) and ta.is_bool and isinstance(
            tb, Elementary) and tb.is_bool
        if op in ("AND_THEN", "OR_ELSE"):
            if not both_bool:
                raise self.ctx.error(f"type mismatch: {op} needs BOOL operands, found "
                                     f"{ta} and {tb}", node)
            py = "and" if op == "AND_THEN" else "or"
            return Expr(f"({a.code} {py} {b.code})", BOOL)
        sym = {"AND": "&", "&": "&", "OR": "|", "XOR": "^"}[op]
        if both_bool:
            # & | ^ evaluate both operands as the standard says (calls have effects).
            return Expr(f"({a.code} {sym} {b.code})", BOOL, const=_fold(sym, a, b))
        if isinstance(ta, Elementary) and ta.is_int and isinstance(tb, Elementary) and \
                tb.is_int:
            t = int_result(ta, tb)
            folded = _fold(sym, a, b)
            if folded is not None:
                return register_const(folded, t)
            return register_result(f"({a.code} {sym} {b.code})", t,
                                   ir.bitwise(sym, a.int_range(), b.int_range()))
        raise self.ctx.error(f"type mismatch: {op} needs two BOOL or two bit strings, found "
                             f"{ta} and {tb}", node)

    def compare(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a = b``, ``<>``, ``<``, ... (also ``EQ(a, b)``, ...): a BOOL."""
        same = interface_compare(self.ctx, op, a, b, node)
        if same is not None:
            return same
        ptr = pointer_compare(self.ctx, _COMPARE[op], a, b, node)
        if ptr is not None:
            return ptr
        # An enumeration beside a real is its base type's integer, as in ``e + 1.5``.
        if isinstance(b.type, Elementary) and b.type.is_real:
            a = enum_operand(self.ctx, a, node)
        if isinstance(a.type, Elementary) and a.type.is_real:
            b = enum_operand(self.ctx, b, node)
        a, b = _fitted(a, b.type), _fitted(b, a.type)
        if not same_family(a.type, b.type) or isinstance(a.type, (ArrayType, StructType)):
            raise self.ctx.error(f"type mismatch: cannot compare {a.type} with {b.type}", node)
        py = _COMPARE[op]
        ta, tb = a.type, b.type
        if isinstance(ta, Elementary) and isinstance(tb, Elementary) and ta.is_numeric and \
                tb.is_numeric and (ta.is_real or tb.is_real):
            # Compared as numbers of the common real type: the integer or the literal
            # is converted first (REAL r = 0.1 compares r with REAL#0.1).
            t = real_result(ta, tb)
            return _folded_compare(f"({_real_operand(a, t)} {py} {_real_operand(b, t)})",
                                   a, b)
        return _folded_compare(f"({a.code} {py} {b.code})", a, b)

    def arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        """``a + b``, ``-``, ``*``, ``/``, ``MOD`` (also ``ADD(a, b, ...)``, ...), with
        TwinCAT's 64-bit intermediates."""
        ptr = pointer_arith(self.ctx, op, a, b, node)
        if ptr is not None:
            return ptr
        ta, tb = a.type, b.type
        if not (isinstance(ta, Elementary) and isinstance(tb, Elementary)):
            raise self.ctx.error(f"type mismatch: {op} needs numbers, found {ta} and {tb}",
                                 node)
        if ta.is_time or tb.is_time:
            return self._time_arith(op, a, b, node)
        if isinstance(ta, EnumType) or not (ta.is_numeric and tb.is_numeric):
            raise self.ctx.error(f"type mismatch: {op} needs numbers, found {ta} and {tb}",
                                 node)
        if ta.is_int and tb.is_int:
            t = int_result(ta, tb)
            if op == "/":
                code = f"_rt_idiv({a.code}, {b.code})"
            elif op == "MOD":
                code = f"_rt_imod({a.code}, {b.code})"
            else:
                code = f"({a.code} {op} {b.code})"
            if a.const is not None and b.const is not None and (op not in ("/", "MOD") or
                                                                b.const != 0):
                from function_blocks.st_runtime.integers import idiv, imod
                x, y = int(a.const), int(b.const)
                if op == "+":
                    value = x + y
                elif op == "-":
                    value = x - y
                elif op == "*":
                    value = x * y
                else:
                    value = idiv(x, y) if op == "/" else imod(x, y)
                return register_const(value, t)
            if op == "-" and ta.name == tb.name and ta.name in ("DT", "DATE", "TOD"):
                scale = "1000.0" if ta.name == "TOD" else "1.0"
                return Expr(f"(({a.code} - {b.code}) / {scale})", TIME)
            interval = {"+": ir.add, "-": ir.sub, "*": ir.mul, "/": ir.div, "MOD": ir.mod}[op]
            return register_result(code, t, interval(a.int_range(), b.int_range()))
        if op == "MOD":
            raise self.ctx.error(f"type mismatch: MOD needs integers, found {ta} and {tb}",
                                 node)
        t = real_result(ta, tb)
        # Each operand is first converted to the result's type (an integer or a literal
        # in a REAL operation becomes a REAL), then the operation is rounded once.
        ca, cb = _real_operand(a, t), _real_operand(b, t)
        code = f"({ca} {op} {cb})"
        fx = fy = None
        if a.const is not None and b.const is not None:
            fx, fy = (float(eval(ca, dict(CONSTANT_NAMES))),  # reprs of two numbers
                      float(eval(cb, dict(CONSTANT_NAMES))))
        if fx is not None and fy is not None and not (op == "/" and fy == 0.0):
            # (a divisor that is 0 as a REAL, REAL#1E-50 too, fails at run time)
            folded = (fx + fy if op == "+" else fx - fy if op == "-" else
                      fx * fy if op == "*" else fx / fy)
            if t.name == "REAL":
                from function_blocks.st_runtime.conversions import f32
                folded = f32(folded)
            return Expr(repr(folded), t, const=folded)
        if t.name == "REAL":
            code = f"_rt_f32{code}"
        return Expr(code, t)

    def _time_arith(self, op: str, a: Expr, b: Expr, node: Any) -> Expr:
        ta, tb = a.type, b.type
        assert isinstance(ta, Elementary) and isinstance(tb, Elementary)
        t = ta if ta.is_time else tb
        if op in ("+", "-") and ta.name in ("DT", "DATE", "TOD") and tb.is_time:
            # DT and DATE count seconds, TOD milliseconds (see integers.INT_TYPES).
            scale = "1000.0" if ta.name == "TOD" else "1.0"
            return Expr(wrap_code(f"int({a.code} {op} {b.code} * {scale})", ta), ta)
        # A TIME is held in seconds on the nanosecond grid: each result is put back on
        # it, so that T#100ms * 3 = T#300ms and T#0.1s + T#0.2s = T#0.3s hold.
        if op in ("+", "-") and ta.is_time and tb.is_time:
            return Expr(f"_rt_time_grid({a.code} {op} {b.code})", t)
        if op == "*" and (ta.is_time != tb.is_time) and (ta.is_numeric or tb.is_numeric):
            return Expr(f"_rt_time_grid({a.code} * {b.code})", t)
        if op == "/" and ta.is_time and tb.is_numeric:
            return Expr(f"_rt_time_grid({a.code} / {b.code})", t)
        if op == "/" and ta.is_time and tb.is_time:
            # TIME / TIME: the quotient of the two counts, truncated toward zero.
            return Expr(f"_rt_time_ratio({a.code}, {b.code})", Elementary("DINT"))
        raise self.ctx.error(f"type mismatch: {ta} {op} {tb} is not defined", node)

    # -- calls ----------------------------------------------------------------

    def call(self, node: Any) -> Expr:
        """A function call in an expression (user FUNCTION or standard function)."""
        if getattr(node, "dereferenced", False):
            raise self.ctx.error("^ after a call is not supported: store the result in "
                                 "a pointer variable first", node)
        node = unqualified_call(self.ctx, node)
        method = method_call(self, node)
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
        pointer = pointer_call(self, key, node) or bound_call(self, key, node)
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
        src = self.expr(params[0].value)
        dest = self.lvalue(params[1].value)
        tmp = self.ctx.temp()
        return query_interface(self.ctx, src, dest, _store_part(dest, tmp), tmp, node)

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
                    stores[pname] = (self.lvalue(p.value), bool(p.inverted))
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
                target = self.lvalue(p.value)
                no_property(self.ctx, target, p)
                args[pname] = self.convert(location_value(target), types[pname], p,
                                           f"VAR_IN_OUT {pname}")
                stores[pname] = (target, False)
            elif pname in sig.inouts and isinstance(fb_type := types[pname], FbType):
                args[pname] = instance_argument(self, p.value, fb_type, pname)
            elif pname in sig.inouts and isinstance(open_t := types[pname], ArrayType) \
                    and open_t.open:
                args[pname] = open_argument(self.ctx, self.expr(p.value), open_t, pname, p)
            elif pname in sig.inouts:
                e = self.expr(p.value)
                args[pname] = e.code
            elif isinstance(generic := types[pname], StructType) and generic.generic:
                args[pname] = any_argument(self, p.value, generic, pname)
            else:
                args[pname] = self.as_type(p.value, types[pname], f"argument {pname}")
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
            value = self.convert(Expr(f"{tmp}[{k}]", t), dest.type, node, f"output {pname}")
            if inverted:
                value = f"(not {value})"
            parts.append(_store_part(dest, value))
        parts.append(f"{tmp}[0]")
        return Expr(f"({', '.join(parts)})[-1]", result_t)


def instance_argument(exprs: ExpressionCompiler, node: Any, fb: FbType, name: str) -> str:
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


def _fitted(e: Expr, t: StType) -> Expr:
    """``e``, or the string constant ``e`` as a value of the character type ``t`` when
    it fits there (``c = 'a'`` compares two CHARs)."""
    if not isinstance(t, Elementary):
        return e
    kind = Elementary(t.name)  # a comparison does not truncate to a declared length
    value = characters.constant_as(e.const, e.type, kind)
    if value is None:
        return e
    return Expr(repr(value), kind if t.is_char else Elementary(t.name, len(value)),
                const=value)


def _real_operand(e: Expr, t: Elementary) -> str:
    """Code of operand ``e`` converted to ``t``, the REAL, LREAL or ANY_REAL type of the
    operation it is an operand of."""
    src = e.type
    assert isinstance(src, Elementary)
    if t.name == "REAL":
        return convert_code(e.code, src, t, e.const, e.int_range() if src.is_int else None)
    if src.is_int:
        return repr(float(e.const)) if e.const is not None else f"float({e.code})"
    return e.code


def _store_part(dest: Expr, value: str) -> str:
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


def shown(e: Expr, node: Any = None) -> str:
    """How a message names expression ``e``: its ST text, else its variable's name (never
    the generated Python)."""
    if node is not None:
        return repr(str(node))
    return repr(e.var.name) if e.var is not None else "the value"


def location_value(target: Expr) -> Expr:
    """The value an l-value holds (for a bit ``x.n`` or a part ``x.%B1``, the part, not
    ``x``)."""
    part = target.part
    if part is None:
        return target
    return Expr(read_code(target.code, part.offset, part.width), PART_TYPES[part.width])


def _scalar_of_numpy(code: str, t: StType) -> str:
    if isinstance(t, Elementary):
        if t.is_bool:
            return f"bool({code})"
        if t.is_int:
            return f"int({code})"
        if t.is_string:
            return f"str({code})"
    if isinstance(t, EnumType):
        return f"int({code})"
    return f"float({code})"


def _fold(sym: str, a: Expr, b: Expr) -> Any:
    if a.const is None or b.const is None:
        return None
    if sym == "&":
        return a.const & b.const
    if sym == "|":
        return a.const | b.const
    return a.const ^ b.const


__all__ = ["ANY_INT", "Expr", "ExpressionCompiler"]


def _folded_compare(code: str, a: Expr, b: Expr) -> Expr:
    """A comparison, a constant when both operands are (``c : BOOL := (n - 5 = 5)`` in a
    VAR CONSTANT, a CASE label); its code is then made of the constants' reprs."""
    if a.const is None or b.const is None:
        return Expr(code, BOOL)
    try:
        value = bool(eval(code, dict(CONSTANT_NAMES)))
    except Exception:  # an operand's code that is not a plain repr: left to run time
        return Expr(code, BOOL)
    return Expr(repr(value), BOOL, const=value)


def unqualified(ctx: PouContext, node: Any) -> Any:
    """``Lib.name...`` with the library namespaces left out (``TcUnit.RUN`` -> ``RUN``,
    ``TcUnit.GVL_Param_TcUnit.X`` -> ``GVL_Param_TcUnit.X``); ``node`` itself when it
    starts with no namespace (or with a variable of the POU of that name)."""
    if not isinstance(node, tf.MultiElementVariable):
        return node
    elements = list(node.elements)
    base = node.name
    while (str(base.name).upper() in ctx.library.namespaces
           and str(base.name).upper() not in ctx.scope and not base.dereferenced
           and elements and isinstance(elements[0], tf.FieldSelector)):
        base, elements = elements[0].field, elements[1:]
    if base is node.name:
        return node
    if not elements:
        return base
    return tf.MultiElementVariable(name=base, dereferenced=node.dereferenced,
                                   elements=elements, meta=node.meta)


def unqualified_call(ctx: PouContext, node: Any) -> Any:
    """A call node whose POU name has its library namespaces left out."""
    name = unqualified(ctx, node.name)
    return node if name is node.name else dataclasses.replace(node, name=name)
