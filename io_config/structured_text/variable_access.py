"""Variable access in ST expressions: names (locals, globals, constants, enumeration
values, programs, GVL members) and the selectors after them (subscripts, fields,
instance ports and locals, bits and partial access ``x.%B1``)."""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol

import lark
from blark import transform as tf

from io_config.structured_text.any_inputs import SYSTEM_NAMESPACES
from io_config.structured_text.construct_names import unknown_name, unsupported
from io_config.structured_text.grammar_nodes import PartialAccess
from io_config.structured_text.inheritance import super_expr
from io_config.structured_text.library_namespaces import unqualified
from io_config.structured_text.methods import is_this, this_expr, this_member
from io_config.structured_text.open_arrays import open_index
from io_config.structured_text.partial_access import PART_TYPES, PartSelect, read_code
from io_config.structured_text.pointer_code import deref, pointer_index, union_member
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.program_access import program_expr, program_variable
from io_config.structured_text.properties import after_property, property_expr, this_property
from io_config.structured_text.symbols import VarKind, py_field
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
    is_scalar,
)


class AccessCompiler(Protocol):
    """What variable access needs of the expression compiler
    (:class:`~io_config.structured_text.expressions.ExpressionCompiler`): the POU, its
    expressions, values and conversions (a pointer's subscript)."""

    ctx: PouContext
    raw_references: bool

    def expr(self, node: Any, lvalue: bool = False) -> Expr: ...

    def rvalue(self, node: Any) -> Expr: ...

    def convert(self, e: Expr, target: StType, node: Any, what: str = "assignment") -> str: ...


class VariableAccess:
    """Compiles the variables, and the selections from them, of one POU."""

    def __init__(self, exprs: AccessCompiler) -> None:
        self.exprs = exprs
        self.ctx = exprs.ctx

    def simple_variable(self, node: Any, lvalue: bool) -> Expr:
        """A name (``x``, ``p^``, ``THIS^``): a variable of the POU, a property of its
        block, a global, a constant, an enumeration value or a program."""
        name = str(node.name)
        key = name.upper()
        this = this_expr(self.ctx, node) or super_expr(self.ctx, node)
        if this is not None:
            return this
        if node.dereferenced:
            plain = dataclasses.replace(node, dereferenced=False)
            return deref(self.ctx, self.simple_variable(plain, False), node)
        e = self._variable(node, name, key, lvalue)
        if (isinstance(e.type, PointerType) and e.type.reference
                and not self.exprs.raw_references):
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
            return self.multi_element_variable(tf.MultiElementVariable(
                name=tf.SimpleVariable(name=lark.Token("IDENTIFIER", first),
                                       dereferenced=False, meta=node.meta),
                dereferenced=False, elements=[tf.FieldSelector(
                    field=tf.SimpleVariable(name=lark.Token("IDENTIFIER", part),
                                            dereferenced=False, meta=node.meta),
                    dereferenced=False, meta=node.meta) for part in rest],
                meta=node.meta), lvalue)
        raise self.ctx.error(unknown_name(self.ctx.library, name), node)

    def enumerated_value(self, node: Any) -> Expr:
        """``E#Value`` (or a bare ``Value``): the value of an enumeration."""
        name = str(node.name)
        if node.type_name is None:
            return self.simple_variable(tf.SimpleVariable(name=node.name, dereferenced=False),
                                        False)
        etype = self.ctx.library.types.get(str(node.type_name).upper())
        if not isinstance(etype, EnumType):
            raise self.ctx.error(f"unknown enumeration type {str(node.type_name)!r}", node)
        if name.upper() not in etype.values:
            raise self.ctx.error(f"{etype.name} has no value {name!r}", node)
        value = etype.values[name.upper()]
        return Expr(repr(value), etype, const=value)

    def multi_element_variable(self, node: Any, lvalue: bool) -> Expr:
        """A name followed by selectors (``a[i].x``, ``GVL.v``, ``E.Value``,
        ``fb.q``)."""
        local = unqualified(self.ctx, node)
        if local is not node:
            return self.exprs.expr(local, lvalue)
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
        e = self.simple_variable(node.name, lvalue=False)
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
                    or (e.type.reference and not self.exprs.raw_references)):
                e = deref(self.ctx, e, el)
        return e

    def _subscript(self, e: Expr, el: Any) -> Expr:
        t = e.type
        if isinstance(t, PointerType) and not t.reference:
            return pointer_index(self.exprs, e, el)
        if not isinstance(t, ArrayType):
            raise self.ctx.error(f"cannot index {shown(e)} of type {t}: not an array", el)
        subs = list(el.subscripts)
        if len(subs) > len(t.bounds):
            raise self.ctx.error(f"too many subscripts for {t}", el)
        code = e.code
        element_of = None
        for k, (sub, (lo, hi)) in enumerate(zip(subs, t.bounds, strict=False)):
            row = code
            idx = self.exprs.rvalue(sub)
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
            return member if member is not None else self.simple_variable(el.field, lvalue)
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



def shown(e: Expr, node: Any = None) -> str:
    """How a message names expression ``e``: its ST text, else its variable's name (never
    the generated Python)."""
    if node is not None:
        return repr(str(node))
    return repr(e.var.name) if e.var is not None else "the value"
