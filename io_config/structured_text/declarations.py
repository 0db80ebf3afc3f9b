"""Types and initial values from blark declaration nodes."""

from __future__ import annotations

import dataclasses
from typing import Any

from blark import transform as tf

from io_config.structured_text import characters
from io_config.structured_text.any_inputs import generic_type
from io_config.structured_text.checked_store_code import checked_store
from io_config.structured_text.construct_names import unsupported
from io_config.structured_text.conversion_code import convert_code, same_family
from io_config.structured_text.expressions import ExpressionCompiler
from io_config.structured_text.int_ranges import type_range
from io_config.structured_text.pointer_code import wrap_indirection
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import py_field
from io_config.structured_text.types import (
    DEFAULT_STRING_LENGTH,
    ELEMENTARY_NAMES,
    TYPE_ALIASES,
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    StructType,
    StType,
    default_value,
)


class TypeResolver:
    """Resolves type specifications against the library of a :class:`PouContext`."""

    def __init__(self, ctx: PouContext) -> None:
        self.ctx = ctx
        self.exprs = ExpressionCompiler(ctx)

    # -- types -------------------------------------------------------------------

    def resolve(self, spec: Any, where: Any = None) -> StType:
        """The ST type of a specification node or type-name token.

        Raises
        ------
        StSemanticError
            For an unknown type, a pointer or reference, a bad bound.
        """
        if spec is None:
            raise self.ctx.error("missing type", where)
        if isinstance(spec, (tf.SimpleSpecification,)):
            return self.resolve(spec.type, spec)
        if isinstance(spec, tf.IndirectSimpleSpecification):
            t = self.resolve(spec.type, spec)
            params = list(getattr(spec, "init_parameters", None) or [])
            if (isinstance(t, Elementary) and t.is_string and len(params) == 1
                    and params[0].name is None):
                # ``FUNCTION F : STRING(255)``: blark reads the length as a parameter.
                t = Elementary(t.name, self._const_int(params[0].value, spec))
            return wrap_indirection(t, spec.indirection)
        if isinstance(spec, tf.DataType):
            return wrap_indirection(self.resolve(spec.type_name, spec), spec.indirection)
        if isinstance(spec, tf.StringTypeSpecification):
            length = DEFAULT_STRING_LENGTH
            if spec.length is not None:
                length = self._const_int(spec.length.length, spec)
            return Elementary(str(spec.type_name).upper(), length)
        if isinstance(spec, tf.ArraySpecification):
            bounds: list[tuple[int, int]] = []
            if spec.subranges and all(isinstance(s, tf.FullSubrange) for s in spec.subranges):
                elem = self.resolve(spec.type, spec)
                if isinstance(elem, ArrayType):
                    raise self.ctx.error("ARRAY[*] OF ARRAY is not supported", where)
                return ArrayType(elem, tuple((0, -1) for _ in spec.subranges), open=True)
            for sub in spec.subranges:
                if not isinstance(sub, tf.PartialSubrange):
                    raise self.ctx.error("ARRAY[*] needs * in every dimension", where)
                lo = self._const_int(sub.start, spec)
                hi = self._const_int(sub.stop, spec)
                if hi < lo:
                    raise self.ctx.error(f"empty array bounds [{lo}..{hi}]", spec)
                bounds.append((lo, hi))
            elem = self.resolve(spec.type, spec)
            if isinstance(elem, ArrayType):
                return ArrayType(elem.elem, (*bounds, *elem.bounds))
            return ArrayType(elem, tuple(bounds))
        if isinstance(spec, tf.SubrangeSpecification):
            base = self.resolve(spec.type_name, spec)
            if isinstance(spec.subrange, tf.PartialSubrange):
                return self._subrange(base, spec.subrange, spec)
            return base  # a named subrange type, or INT(*): the whole base type
        if isinstance(spec, tf.EnumeratedSpecification):
            if spec.type_name is not None and not spec.values:
                return self.resolve(spec.type_name, spec)
            enum = EnumType(f"<enum at line {_line(spec)}>")
            self.fill_enum(enum, spec)
            # Its values are named in the POU that declares it, unqualified.
            self.ctx.local_enums.append(enum)
            return enum
        if isinstance(spec, (str,)):
            name = self.ctx.library.local_name(str(spec))
            key = TYPE_ALIASES.get(name.upper(), name.upper())
            if key == "STRING" or key == "WSTRING":
                return Elementary(key, DEFAULT_STRING_LENGTH)
            if key in ELEMENTARY_NAMES:
                return Elementary(key)
            lib = self.ctx.library
            generic = generic_type(lib, key)
            if generic is not None:
                return generic
            if key in lib.types:
                return lib.types[key]
            if key in lib.broken:
                raise self.ctx.error(f"uses {name}, which does not compile", where)
            if key in lib.fb_types:
                return lib.fb_types[key]
            raise self.ctx.error(f"unknown type {name!r}", where if where is not None else spec)
        raise self.ctx.error(unsupported(spec, "as a type"), where)

    def fill_enum(self, enum: EnumType, spec: Any) -> None:
        """Give an enumeration its base type and values (implicit ones count on from the
        last; every one must fit the base type).

        Raises
        ------
        StSemanticError
            For a base type that is not an integer, a value outside it, a name given
            twice.
        """
        if spec.type_name is not None:
            base = self.resolve(spec.type_name, spec)
            if not (isinstance(base, Elementary) and base.is_int):
                raise self.ctx.error(f"the base type of an enumeration must be an integer "
                                     f"type, found {base}", spec)
            enum.base = base
        lo, hi = type_range(enum.base)
        nxt = 0
        for v in spec.values:
            if v.value is not None:
                nxt = self._const_int(v.value, spec)
            key = str(v.name).upper()
            if key in enum.values:
                raise self.ctx.error(f"enumeration value {str(v.name)!r} is given twice", v)
            if not lo <= nxt <= hi:
                raise self.ctx.error(f"enumeration value {v.name} = {nxt} outside its "
                                     f"base type {enum.base}", v)
            enum.values[key] = nxt
            nxt += 1

    def _subrange(self, base: StType, sub: Any, where: Any) -> Elementary:
        """``base(lo..hi)``: bounds that are constants inside an integer base type; a
        variable of it starts at the lower bound (IEC 61131-3's initial value of a
        subrange) unless its declaration says else."""
        if not (isinstance(base, Elementary) and base.is_int):
            raise self.ctx.error(f"a subrange needs an integer base type, found {base}",
                                 where)
        lo = self._const_int(sub.start, where)
        hi = self._const_int(sub.stop, where)
        t_lo, t_hi = type_range(base)
        if hi < lo:
            raise self.ctx.error(f"empty subrange {base}({lo}..{hi})", where)
        if lo < t_lo or hi > t_hi:
            raise self.ctx.error(f"subrange {base.name}({lo}..{hi}) outside its base type "
                                 f"{base.name}", where)
        default = base.default if base.default is not None and lo <= base.default <= hi \
            else lo
        return dataclasses.replace(base, subrange=(lo, hi), default=default)

    def _const_int(self, node: Any, where: Any) -> int:
        e = self.exprs.rvalue(node)
        if not isinstance(e.const, int) or isinstance(e.const, bool):
            raise self.ctx.error("expected a constant integer", where)
        return e.const

    # -- initial values ------------------------------------------------------------

    def init_code(self, t: StType, value: Any, where: Any) -> str:
        """Python expression that makes a fresh initial value of type ``t``.

        ``value`` is the declaration's initialiser node (None: the type's default).
        """
        if isinstance(t, ArrayType):
            return self._array_init(t, value, where)
        if isinstance(t, StructType):
            return self._struct_init(t, value, where)
        if isinstance(t, FbType):
            raise self.ctx.error("internal: FB instances are made by the POU compiler", where)
        if value is None:
            return repr(default_value(t))
        if isinstance(value, tf.EnumeratedValue):
            key = str(value.name).upper()
            enum = t if isinstance(t, EnumType) else None
            if enum is None or key not in enum.values:
                raise self.ctx.error(f"unknown enumeration value {str(value.name)!r}", where)
            return repr(enum.values[key])
        e = self.exprs.rvalue(value)
        if e.const is None:
            raise self.ctx.error("expected a constant initial value", where)
        if isinstance(t, Elementary) and t.is_bool and e.const in (0, 1) and isinstance(
                e.type, Elementary) and e.type.name == "ANY_INT":
            return repr(bool(e.const))
        fitted = characters.constant_as(e.const, e.type, t)
        if fitted is not None:
            return repr(fitted)
        if not same_family(e.type, t):
            raise self.ctx.error(f"type mismatch in initial value: expected {t}, found "
                                 f"{e.type}", where)
        return checked_store(convert_code(repr(e.const), e.type, t, e.const), t, e.const,
                             None, where)

    def _array_init(self, t: ArrayType, value: Any, where: Any) -> str:
        shape = [hi - lo + 1 for lo, hi in t.bounds]
        total = 1
        for n in shape:
            total *= n
        if value is None:
            value = t.default
        if value is None:
            flat = [self.init_code(t.elem, None, where)] if not isinstance(
                t.elem, (StructType, ArrayType)) else None
            if flat is not None:
                return _nest_repeat(flat[0], shape)
            return _nest_make(self.init_code(t.elem, None, where), shape)
        items = self._flatten(value, t.elem, where)
        if len(items) > total:
            raise self.ctx.error(f"{len(items)} initial values for an array of {total}", where)
        items += [self.init_code(t.elem, None, where)] * (total - len(items))
        return _nest_list(items, shape)

    def _flatten(self, value: Any, elem: StType, where: Any) -> list[str]:
        if isinstance(value, tf.ArrayInitialization):
            out: list[str] = []
            for el in value.elements:
                count = 1
                if el.count is not None:
                    count = self._const_int(el.count, where)
                out.extend(self._flatten(el.element, elem, where) * count)
            return out
        if isinstance(value, tf.ArrayInitialElement):
            return self._flatten(value.element, elem, where) * (
                1 if value.count is None else self._const_int(value.count, where))
        return [self.init_code(elem, value, where)]

    def _struct_init(self, t: StructType, value: Any, where: Any) -> str:
        if value is None:
            return f"{t.py_name}()"
        if t.union:
            raise self.ctx.error(f"an initial value of the UNION {t.name} is not supported: "
                                 "assign a member in the body", where)
        init = value.init if isinstance(value, tf.InitializedStructure) else value
        if (isinstance(init, tf.ArrayInitialization) and len(init.elements) == 1
                and init.elements[0].count is None
                and isinstance(init.elements[0].element, tf.StructureInitialization)):
            # blark reads a nested ``(x := 1, y := 2)`` as a one-element array of it.
            init = init.elements[0].element
        pairs: list[tuple[Any, Any]]
        if isinstance(init, tf.StructureInitialization):
            pairs = [pair for el in init.elements for pair in _split_misread(el)]
        elif (isinstance(init, tf.ParenthesizedExpression)
              and isinstance(init.expr, tf.BinaryOperation) and str(init.expr.op) == ":="
              and isinstance(init.expr.left, tf.SimpleVariable)):
            # blark reads a one-field ``(a := 1)`` in VAR_GLOBAL as an assignment in
            # parentheses.
            pairs = [(init.expr.left.name, init.expr.right)]
        else:
            raise self.ctx.error(f"expected a structure initialiser for {t.name}", where)
        parts: list[str] = []
        for name, value_node in pairs:
            fname = str(name).upper() if name is not None else ""
            f = t.fields.get(fname)
            if f is None:
                raise self.ctx.error(f"{t.name} has no field {str(name)!r}", where)
            parts.append(f"{py_field(fname)}={self.init_code(f[1], value_node, where)}")
        return f"{t.py_name}.make({', '.join(parts)})"


def _split_misread(el: Any) -> list[tuple[Any, Any]]:
    """The field initialisers in one element of a structure initialiser.

    blark can read ``(x := 1, s := (f := 2), a := [0])`` as ``x := 1, s := (f := 2)``,
    an array without brackets whose second element is an assignment: each such
    ``name := value`` is the next field's.
    """
    value = el.value
    if not (isinstance(value, tf.ArrayInitialization) and not value.brackets):
        return [(el.name, value)]
    elements = _bracketless_elements(value)
    if not (len(elements) > 1 and elements[0].count is None
            and all(_is_field_assignment(e) for e in elements[1:])):
        return [(el.name, value)]
    rest = [(e.element.left.name, e.element.right) for e in elements[1:]]
    return [(el.name, elements[0].element), *rest]


def _bracketless_elements(value: Any) -> list[Any]:
    """The elements of a bracketless array, those of the bracketless arrays it nests
    in place (blark nests ``x := 1, y := 2, z := 3`` so)."""
    out: list[Any] = []
    for e in value.elements:
        inner = e.element
        if (e.count is None and isinstance(inner, tf.ArrayInitialization)
                and not inner.brackets):
            out += _bracketless_elements(inner)
        else:
            out.append(e)
    return out


def _is_field_assignment(e: Any) -> bool:
    node = e.element
    return (e.count is None and isinstance(node, tf.BinaryOperation)
            and str(node.op) == ":=" and isinstance(node.left, tf.SimpleVariable))


def _line(node: Any) -> int:
    meta = getattr(node, "meta", None)
    return int(getattr(meta, "line", 0) or 0)


def _nest_repeat(item: str, shape: list[int]) -> str:
    if len(shape) == 1:
        return f"[{item}] * {shape[0]}"
    return f"[{_nest_repeat(item, shape[1:])} for _ in range({shape[0]})]"


def _nest_make(item: str, shape: list[int]) -> str:
    if len(shape) == 1:
        return f"[{item} for _ in range({shape[0]})]"
    return f"[{_nest_make(item, shape[1:])} for _ in range({shape[0]})]"


def _nest_list(items: list[str], shape: list[int]) -> str:
    if len(shape) == 1:
        return "[" + ", ".join(items) + "]"
    step = len(items) // shape[0]
    return "[" + ", ".join(_nest_list(items[i * step:(i + 1) * step], shape[1:])
                           for i in range(shape[0])) + "]"
