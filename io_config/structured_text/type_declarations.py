"""The TYPE declarations of pass 1: enumerations (``strict``, ``qualified_only``),
aliases with their initial values, STRUCTs (``EXTENDS``, ``pack_mode``) and UNIONs."""

from __future__ import annotations

import dataclasses
from typing import Any

from blark import transform as tf

from io_config.structured_text.construct_names import unsupported
from io_config.structured_text.declaration_values import (
    constant_value,
    declared_type,
    variable_name,
)
from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pragmas import (
    PACK_PRAGMA,
    QUALIFIED_PRAGMA,
    STRICT_PRAGMA,
    has_pragma,
    pragma_value,
)
from io_config.structured_text.symbols import Library
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    InterfaceType,
    StructType,
    StType,
)


class TypeDeclarations:
    """The TYPEs of a library: added while the sources are read, resolved once every
    name is known."""

    def __init__(self, library: Library, diag: StDiagnostics) -> None:
        self.library = library
        self.diag = diag
        #: The declarations and their files, in source order.
        self.nodes: list[tuple[Any, str]] = []
        self.strict_types: set[int] = set()  # ids of enum declarations marked 'strict'
        self.qualified_types: set[int] = set()  # ... and 'qualified_only'
        #: ids of struct declarations with a 'pack_mode': (value, file, line, column).
        self.packed_types: dict[int, tuple[str, str, int, int]] = {}

    def add(self, item: Any, file: str) -> None:
        """Add the TYPE declaration ``item`` of ``file``, with its pragmas."""
        if item.declaration is None:
            return
        self.nodes.append((item.declaration, file))
        for pragma, marked in ((STRICT_PRAGMA, self.strict_types), (
                QUALIFIED_PRAGMA, self.qualified_types)):
            if has_pragma(item, pragma) or has_pragma(item.declaration, pragma):
                marked.add(id(item.declaration))
        pack = pragma_value(item, PACK_PRAGMA) or pragma_value(item.declaration, PACK_PRAGMA)
        if pack is not None:
            self.packed_types[id(item.declaration)] = (pack, file, *position(item.declaration))

    def _pack(self, decl: Any) -> int:
        """The largest alignment of a struct's members its ``{attribute 'pack_mode' :=
        'n'}`` allows (Beckhoff Infosys, "Attribute 'pack_mode'": 0 and 1 no gaps, 2, 4,
        8); 0 without the attribute (TwinCAT's x64 default, 8)."""
        given = self.packed_types.get(id(decl))
        if given is None:
            return 0
        value, file, line, col = given
        if value not in ("0", "1", "2", "4", "8"):
            self.diag.add(file, line, col, f"pack_mode {value!r}: expected 0, 1, 2, 4 or 8")
            return 0
        return max(int(value), 1)

    def resolve(self) -> None:
        """Resolve every TYPE added: enumerations, aliases, structs after the structs
        they extend, unions."""
        lib = self.library
        nodes = self.nodes
        for decl, _file in nodes:
            key = str(decl.name).upper()
            if isinstance(decl, tf.StructureTypeDeclaration):
                lib.types[key] = StructType(str(decl.name), py_name=f"_st_{key}",
                                            pack=self._pack(decl))
            elif isinstance(decl, tf.UnionTypeDeclaration):
                lib.types[key] = StructType(str(decl.name), py_name=f"_st_{key}", union=True)
            elif isinstance(decl, tf.EnumeratedTypeDeclaration):
                lib.types[key] = EnumType(str(decl.name))
        for decl, file in nodes:
            ctx = PouContext(self.library, self.diag, file)
            resolver = TypeResolver(ctx)
            key = str(decl.name).upper()
            try:
                if isinstance(decl, tf.EnumeratedTypeDeclaration):
                    enum = lib.types[key]
                    assert isinstance(enum, EnumType)
                    enum.strict = id(decl) in self.strict_types
                    enum.qualified_only = id(decl) in self.qualified_types
                    resolver.fill_enum(enum, decl.init.spec)
                    if getattr(decl.init, "value", None) is not None:
                        enum.default = constant_value(resolver, enum, decl.init.value, decl)
            except StSemanticError as err:
                ctx.report(err, decl)
        pending = [(d, f) for d, f in nodes if not isinstance(
            d, (tf.EnumeratedTypeDeclaration, tf.StructureTypeDeclaration,
                tf.UnionTypeDeclaration))]
        for _ in range(3):  # aliases of aliases, in any order
            left: list[tuple[Any, str, StSemanticError, PouContext]] = []
            for decl, file in pending:
                ctx = PouContext(self.library, self.diag, file)
                try:
                    lib.types[str(decl.name).upper()] = self._alias(decl, ctx)
                except StSemanticError as problem:
                    left.append((decl, file, problem, ctx))
            pending = [(d, f) for d, f, _, _ in left]
            if not left:
                break
        else:
            for item in left:
                item[3].report(item[2])
        structs = {str(d.name).upper(): (d, f) for d, f in nodes
                   if isinstance(d, tf.StructureTypeDeclaration)}
        done: set[str] = set()
        for key in structs:
            self._struct_with_base(key, structs, done, [])
        for decl, file in nodes:
            if isinstance(decl, tf.UnionTypeDeclaration):
                self._union(decl, file)

    def _union(self, decl: Any, file: str) -> None:
        """A UNION's members (each an elementary type, an array, a struct or a
        pointer: something with a byte image)."""
        un = self.library.types[str(decl.name).upper()]
        assert isinstance(un, StructType)
        ctx = PouContext(self.library, self.diag, file)
        resolver = TypeResolver(ctx)
        for el in decl.declarations:
            try:
                t = resolver.resolve(el.spec, el)
                if isinstance(t, (FbType, InterfaceType)):
                    raise ctx.error(f"a UNION cannot hold {t} (it has no byte image)", el)
                un.fields[str(el.name).upper()] = (str(el.name), t, None)
            except StSemanticError as err:
                ctx.report(err, el)

    def _struct_with_base(self, key: str, structs: dict[str, tuple[Any, str]],
                          done: set[str], path: list[str]) -> None:
        """Fill the struct ``key`` after the struct it EXTENDS (whose fields come
        first)."""
        if key in done:
            return
        decl, file = structs[key]
        base = str(decl.extends.interfaces[0]).upper() if decl.extends is not None and \
            decl.extends.interfaces else ""
        if base in structs and base not in path:
            self._struct_with_base(base, structs, done, [*path, key])
        done.add(key)
        self._struct(decl, file)

    def _alias(self, decl: Any, ctx: PouContext) -> StType:
        """The type a ``TYPE name : ... END_TYPE`` names, with its initial value."""
        resolver = TypeResolver(ctx)
        if isinstance(decl, tf.StringTypeDeclaration):
            t = resolver.resolve(decl.string_type, decl)
            value = getattr(decl, "value", None)
        else:
            init = getattr(decl, "init", None)
            spec = getattr(init, "spec", None)
            if spec is None:
                raise ctx.error(unsupported(decl, "as a TYPE"), decl)
            t = resolver.resolve(spec, decl)
            value = getattr(init, "value", None)
        if value is not None and isinstance(t, Elementary):
            # Every variable of the type starts there unless its declaration says else.
            return dataclasses.replace(t, default=constant_value(resolver, t, value, decl))
        if value is not None and isinstance(t, ArrayType):
            resolver.init_code(t, value, decl)  # checked here, at the TYPE
            return dataclasses.replace(t, default=value)
        if value is not None:
            # (not ignored: a variable of the type would start elsewhere than written)
            raise ctx.error(f"an initial value of the TYPE {decl.name} ({t}) is not "
                            "supported: give it in each declaration", decl)
        return t

    def _struct(self, decl: Any, file: str) -> None:
        st = self.library.types[str(decl.name).upper()]
        assert isinstance(st, StructType)
        ctx = PouContext(self.library, self.diag, file)
        resolver = TypeResolver(ctx)
        if decl.extends is not None and decl.extends.interfaces:
            base_name = str(decl.extends.interfaces[0])
            base = self.library.struct(base_name.upper())
            if base is None or base is st:
                ctx.report(ctx.error(f"{decl.name} EXTENDS {base_name}: there is no "
                                     f"STRUCT {base_name} to extend", decl))
            else:
                st.fields.update(base.fields)  # the base's fields first
        for el in decl.declarations:
            try:
                t, value = declared_type(el.init, resolver, el)
                for var in el.variables:
                    fname = variable_name(var)
                    st.fields[fname.upper()] = (fname, t, value)
            except StSemanticError as err:
                ctx.report(err, el)
