"""Pass 1 of the ST compiler: index the symbols and resolve the types.

Every TYPE, VAR_GLOBAL, FUNCTION_BLOCK, PROGRAM and FUNCTION of a set of parsed sources
gets its entry in one :class:`~io_config.structured_text.symbols.Library` (types with
their initial values, FB ports, function signatures, global constants) before any body
is compiled, so that a POU may use what a later file declares. Problems are reported to
the diagnostics with their position and the POU is marked broken; the other POUs go on.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from blark import transform as tf

from io_config.structured_text.any_inputs import register as register_system_types
from io_config.structured_text.construct_names import unsupported, unsupported_kind
from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.grammar_nodes import PropertyWithAccessors
from io_config.structured_text.inheritance import (
    flags,
    instance_check,
    link_bases,
    merge_members,
)
from io_config.structured_text.interfaces import check_implements, link_interfaces
from io_config.structured_text.lifecycle import lifecycle_problem
from io_config.structured_text.methods import (
    MethodNode,
    access_of,
    action_node,
    method_name,
)
from io_config.structured_text.pointer_code import wrap_indirection
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.properties import ACCESSOR_ATTR
from io_config.structured_text.source import StSource
from io_config.structured_text.symbols import (
    FunctionSig,
    Library,
    MethodSig,
    PropertySig,
    VarInfo,
    VarKind,
    py_field,
    py_local,
)
from io_config.structured_text.typed_expr import CONSTANT_NAMES
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    InterfaceType,
    PortInfo,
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
_PYTHON_PRAGMA = re.compile(r"\{\s*attribute\s+'python'\s*:=\s*'([\w.]+:\w+)'\s*\}", re.I)
_PARAM_PRAGMA = re.compile(r"\{\s*attribute\s+'parameter'\s*\}", re.I)
_STRICT_PRAGMA = re.compile(r"\{\s*attribute\s+'strict'\s*\}", re.I)
_QUALIFIED_PRAGMA = re.compile(r"\{\s*attribute\s+'qualified_only'\s*\}", re.I)
_PACK_PRAGMA = re.compile(r"\{\s*attribute\s+'pack_mode'\s*:=\s*'(\d+)'\s*\}", re.I)



@dataclass
class PouNode:
    """One parsed POU and where it comes from (``kind``: FUNCTION_BLOCK, also for a
    PROGRAM, or FUNCTION)."""

    node: Any
    file: str
    kind: str
    name: str


@dataclass
class _Declarations:
    """A stand-in POU node for :meth:`SymbolIndex.variables`: a METHOD's sections."""

    declarations: list[Any]
    meta: Any = None


class SymbolIndex:
    """The symbols of all POUs of a set of parsed sources (pass 1)."""

    def __init__(self, sources: list[StSource], diag: StDiagnostics) -> None:
        self.sources = sources
        self.diag = diag
        self.library = Library()
        register_system_types(self.library)  # a declaration may name __SYSTEM.TYPE_CLASS
        self.pous: list[PouNode] = []
        self.python_functions: dict[str, str] = {}
        self.global_files: dict[str, str] = {}
        self.strict_types: set[int] = set()  # ids of enum declarations marked 'strict'
        self.qualified_types: set[int] = set()  # ... and 'qualified_only'
        #: ids of struct declarations with a 'pack_mode': (value, file, line, column).
        self.packed_types: dict[int, tuple[str, str, int, int]] = {}
        self.globals_known = False  # VAR_GLOBALs come after the POUs' signatures
        self.methods: list[MethodNode] = []
        self.interfaces: list[tuple[str, Any, str]] = []
        self._pou_nodes: dict[str, PouNode] = {}
        self.properties: list[MethodNode] = []
        #: The GET and SET of every property, each compiled as a method.
        self.accessors: list[tuple[MethodNode, MethodSig]] = []

    def collect(self) -> None:
        """Register every type, constant, FB type and function signature."""
        type_nodes: list[tuple[Any, str]] = []
        global_nodes: list[tuple[Any, str]] = []
        for src in self.sources:
            owner = ""  # the last FUNCTION_BLOCK or PROGRAM: a METHOD after it is its
            for item in src.items:
                if isinstance(item, tf.DataTypeDeclaration):
                    if item.declaration is not None:
                        type_nodes.append((item.declaration, src.path))
                        for pragma, marked in ((_STRICT_PRAGMA, self.strict_types), (
                                _QUALIFIED_PRAGMA, self.qualified_types)):
                            if _has_pragma(item, pragma) or _has_pragma(item.declaration,
                                                                        pragma):
                                marked.add(id(item.declaration))
                        pack = _pragma_value(item, _PACK_PRAGMA) or _pragma_value(
                            item.declaration, _PACK_PRAGMA)
                        if pack is not None:
                            self.packed_types[id(item.declaration)] = (
                                pack, src.path, *position(item.declaration))
                elif isinstance(item, (tf.FunctionBlock, tf.Program)):
                    self._pou(item, src.path, "FUNCTION_BLOCK")
                    owner = str(item.name)
                elif isinstance(item, tf.Interface):
                    self._interface(item, src.path)
                    owner = str(item.name)
                elif isinstance(item, tf.Method):
                    self._method(item, src.path, owner)
                elif isinstance(item, tf.Action):
                    self._method(action_node(item), src.path, owner, what="ACTION")
                elif isinstance(item, PropertyWithAccessors):
                    self._method(item, src.path, owner, self.properties, "PROPERTY")
                elif isinstance(item, tf.Property):
                    line, col = position(item)
                    self.diag.add(src.path, line, col, f"PROPERTY {item.name}: write its "
                                  "accessors, PROPERTY P : T GET ... END_GET SET ... "
                                  "END_SET END_PROPERTY")
                elif isinstance(item, tf.Function):
                    self._pou(item, src.path, "FUNCTION")
                elif isinstance(item, tf.GlobalVariableDeclarations):
                    global_nodes.append((item, src.path))
                else:
                    line, col = position(item)
                    self.diag.add(src.path, line, col, unsupported(item, "here"))
        self.library.namespaces |= {n.upper() for s in self.sources
                                    for n in s.namespace.split()}
        constants = [g for g in global_nodes if "constant" in str(g[0].attrs or "").lower()]
        for item, file in constants:  # array bounds and string lengths may use them
            self._globals(item, file, scalars_only=True)
        self._types(type_nodes)
        self._standard_fbs()
        for pou in self.pous:  # FB types first: a POU may hold instances of later ones
            if pou.kind == "FUNCTION_BLOCK":
                key = pou.name.upper()
                self.library.fb_types[key] = FbType(pou.name, py_name=f"_fb_{key}")
        blocks = [p for p in self.pous if p.kind == "FUNCTION_BLOCK"]
        order = link_bases(self.library, [(p.name, p.node, p.file) for p in blocks],
                           self.diag)
        by_name = {p.name: p for p in blocks}
        # Bases first: a derived block's class is made after its base's.
        self.pous = [by_name[n] for n in order] + [p for p in self.pous if p not in blocks]
        self._pou_nodes = {p.name.upper(): p for p in self.pous}
        for pou in self.pous:
            ctx = self.ctx(pou.file)
            before = len(self.diag.issues)
            try:
                if pou.kind == "FUNCTION_BLOCK":
                    self._fb_signature(pou, ctx)
                else:
                    self._function_signature(pou, ctx)
            except StSemanticError as err:
                ctx.report(err, pou.node)
            if len(self.diag.issues) > before:
                self.library.broken.add(pou.name.upper())
        for method in self.methods:
            self._method_signature(method)
        for prop in self.properties:
            self._property_signature(prop)
        link_interfaces(self.library, self.interfaces, self.diag)
        merge_members(self.library, order, {p.name.upper(): (p.node, p.file)
                                            for p in blocks}, self.diag)
        check_implements(self.library, [(p.name, p.node, p.file) for p in self.pous
                                        if p.kind == "FUNCTION_BLOCK"], self.diag)
        for item, file in global_nodes:
            self._globals(item, file)
        self.globals_known = True

    def _method(self, node: Any, file: str, last_owner: str,
                into: list[MethodNode] | None = None, what: str = "METHOD") -> None:
        """Attach a METHOD (or PROPERTY) to the block it names or, else, the one before
        it."""
        owner, name = method_name(node)
        owner = owner or last_owner
        line, col = position(node)
        if not owner:
            self.diag.add(file, line, col, f"{what} {name}: no FUNCTION_BLOCK before it "
                          f"to belong to (write it after its block, or {what} Block.Name)")
            return
        if any(m.owner == owner.upper() and m.name.upper() == name.upper()
               for m in self.methods + self.properties):
            self.diag.add(file, line, col, f"{what} {owner}.{name} is declared twice")
            return
        (self.methods if into is None else into).append(
            MethodNode(node, file, owner.upper(), name))

    def _interface(self, node: Any, file: str) -> None:
        """Register an INTERFACE (its methods and properties follow it)."""
        name = str(node.name)
        key = name.upper()
        line, col = position(node)
        if key in self.library.types or any(p.name.upper() == key for p in self.pous):
            self.diag.add(file, line, col, f"{name!r} is declared twice")
            return
        if node.declarations:
            self.diag.add(file, line, col, f"INTERFACE {name}: an interface declares "
                          "methods and properties only, no variables")
        self.library.types[key] = InterfaceType(name)
        self.interfaces.append((name, node, file))

    def _member_owner(self, method: MethodNode, what: str) -> FbType | InterfaceType | None:
        """The block (or interface) a METHOD or PROPERTY belongs to; None (reported)
        when there is none or the name is one of its variables."""
        node = method.node
        line, col = position(node)
        itf = self.library.types.get(method.owner)
        if isinstance(itf, InterfaceType):
            body = getattr(node, "body", None)
            bodies = [getattr(a, "body", None) for a in (getattr(node, "get", None),
                                                         getattr(node, "set", None))]
            if any(getattr(b, "statements", None) for b in [body, *bodies]):
                self.diag.add(method.file, line, col, f"{what} {itf.name}.{method.name}: "
                              "a member of an INTERFACE has no body")
            return itf
        fb = self.library.fb_types.get(method.owner)
        if fb is None or fb.py_name.startswith("_std_"):
            self.diag.add(method.file, line, col, f"{what} {method.name}: there is no "
                          f"FUNCTION_BLOCK {method.owner} to belong to")
            return None
        key = method.name.upper()
        if key in fb.ports or key in self.library.programs.get(method.owner, {}):
            self.diag.add(method.file, line, col, f"{what} {fb.name}.{method.name}: "
                          f"{fb.name} has a variable {method.name!r} already")
            return None
        owner = self._pou_nodes.get(method.owner)
        if owner is not None and owner.file != method.file:
            # Its code is part of the block's class, whose lines name the block's file.
            self.diag.add(method.file, line, col, f"{what} {fb.name}.{method.name}: it "
                          f"must be in the file of {fb.name} ({owner.file})")
            return None
        return fb

    def _method_signature(self, method: MethodNode) -> None:
        """Register the signature of ``method`` with its block's methods."""
        ctx = self.ctx(method.file, "METHOD", method.name)
        node = method.node
        if self._member_owner(method, "METHOD") is None:
            return
        key = method.name.upper()
        line, col = position(node)
        abstract, final = flags(node)
        sig = MethodSig(method.name, None, py_name=f"m_{key}", owner=method.owner,
                        access=access_of(node), attr=f"m_{key}", line=line, column=col,
                        abstract=abstract, final=final)
        before = len(self.diag.issues)
        try:
            if node.return_type is not None:
                spec = getattr(node.return_type, "spec", node.return_type)
                sig.result = TypeResolver(ctx).resolve(spec, node)
            shim = self.method_pou(method)
            self._signature(shim, ctx, sig)
            sig.inst_vars = [v for v in ctx.scope.values() if v.kind is VarKind.INST]
            problem = lifecycle_problem(sig)
            if problem:
                raise ctx.error(problem, node)
        except StSemanticError as err:
            ctx.report(err, node)
        if len(self.diag.issues) > before:
            self.library.broken.add(method.owner)
        self.library.methods.setdefault(method.owner, {})[key] = sig

    def _property_signature(self, prop_node: MethodNode) -> None:
        """Register a PROPERTY and its accessors (each a method of the block)."""
        node = prop_node.node
        if self._member_owner(prop_node, "PROPERTY") is None:
            return
        ctx = self.ctx(prop_node.file, "METHOD", prop_node.name)
        key = prop_node.name.upper()
        line, col = position(node)
        try:
            spec = getattr(node.return_type, "spec", node.return_type)
            t = TypeResolver(ctx).resolve(spec, node)
            if isinstance(t, FbType):
                raise ctx.error(f"PROPERTY {prop_node.name}: an FB instance as a property "
                                "is not supported", node)
        except StSemanticError as err:
            ctx.report(err, node)
            self.library.broken.add(prop_node.owner)
            return
        prop = PropertySig(prop_node.name, t, prop_node.owner, access_of(node))
        for kind, acc in (("GET", node.get), ("SET", node.set)):
            if acc is None:
                continue
            attr = ACCESSOR_ATTR[kind].format(key)
            sig = MethodSig(prop_node.name, t if kind == "GET" else None, py_name=attr,
                            owner=prop_node.owner, attr=attr, line=line, column=col,
                            access=access_of(acc) if acc.access is not None else
                            prop.access)
            if kind == "SET":
                sig.inputs.append((key, t))
            accessor = MethodNode(acc, prop_node.file, prop_node.owner, prop_node.name)
            own = self.ctx(prop_node.file, "METHOD", prop_node.name)
            for v in self.variables(self.method_pou(accessor), own):
                if v.kind not in (VarKind.LOCAL, VarKind.TEMP, VarKind.CONSTANT):
                    self.diag.add(prop_node.file, v.line, v.column, f"the {kind} of "
                                  f"PROPERTY {prop_node.name} declares {v.kind.value} "
                                  f"{v.name}: an accessor has VAR sections only")
                    self.library.broken.add(prop_node.owner)
            setattr(prop, kind.lower(), sig)
            self.accessors.append((accessor, sig))
        self.library.properties.setdefault(prop_node.owner, {})[key] = prop

    def method_pou(self, method: MethodNode) -> PouNode:
        """A METHOD as a POU of its own, for :meth:`variables`."""
        return PouNode(_Declarations(list(method.node.declarations), method.node.meta),
                       method.file, "METHOD", f"{method.owner}_{method.name}")

    def _pou(self, node: Any, file: str, kind: str) -> None:
        name = str(node.name)
        key = name.upper()
        if any(p.name.upper() == key for p in self.pous):
            line, col = position(node)
            self.diag.add(file, line, col, f"{name!r} is declared twice")
            return
        self.pous.append(PouNode(node, file, kind, name))

    def ctx(self, file: str, kind: str = "", name: str = "") -> PouContext:
        """A fresh context for a POU (or a TYPE, a global) of ``file``."""
        return PouContext(self.library, self.diag, file, name, kind)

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

    def _types(self, nodes: list[tuple[Any, str]]) -> None:
        lib = self.library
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
            ctx = self.ctx(file)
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
                        enum.default = self.const_value(resolver, enum, decl.init.value,
                                                         decl)
            except StSemanticError as err:
                ctx.report(err, decl)
        pending = [(d, f) for d, f in nodes if not isinstance(
            d, (tf.EnumeratedTypeDeclaration, tf.StructureTypeDeclaration,
                tf.UnionTypeDeclaration))]
        for _ in range(3):  # aliases of aliases, in any order
            left: list[tuple[Any, str, StSemanticError, PouContext]] = []
            for decl, file in pending:
                ctx = self.ctx(file)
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
        ctx = self.ctx(file)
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
            return dataclasses.replace(t, default=self.const_value(resolver, t, value, decl))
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
        ctx = self.ctx(file)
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
                t, value = self._decl_type(el.init, resolver, el)
                for var in el.variables:
                    fname = _var_name(var)
                    st.fields[fname.upper()] = (fname, t, value)
            except StSemanticError as err:
                ctx.report(err, el)

    def _globals(self, item: Any, file: str, scalars_only: bool = False) -> None:
        ctx = self.ctx(file)
        resolver = TypeResolver(ctx)
        constant = item.attrs is not None and "constant" in str(item.attrs).lower()
        gvl = (item.name or (Path(file).stem if file.endswith(".TcGVL") else "")).upper()
        # A qualified_only GVL's variables are reached as GVL.name only.
        prefix = f"{gvl}." if gvl and _has_pragma(item, _QUALIFIED_PRAGMA) else ""
        for g in item.items:
            names = [str(v) for v in g.spec.variables]
            if gvl:
                self.library.gvls.setdefault(gvl, set()).update(n.upper() for n in names)
            names = [f"{prefix}{n}" for n in names]
            try:
                if scalars_only:
                    try:
                        t, value = self._decl_type(g.init, resolver, g)
                    except StSemanticError:
                        continue  # a type not known yet: the second pass has it
                else:
                    if all(n.upper() in self.library.constants for n in names):
                        continue
                    t, value = self._decl_type(g.init, resolver, g)
                if scalars_only and not is_scalar(t):
                    continue
                if constant and is_scalar(t):
                    e = resolver.exprs.rvalue(value) if value is not None else None
                    if e is None or e.const is None:
                        raise ctx.error("expected a constant value", g)
                    for n in names:
                        self.library.constants[n.upper()] = (t, e.const)
                    continue
                line, col = position(g)
                kind = VarKind.CONSTANT if constant else VarKind.EXTERNAL
                for n in names:
                    # Shared by every POU of the library, as globals are on a PLC.
                    self.library.globals[n.upper()] = VarInfo(
                        n, t, kind, "", f"_G.{py_field(n.replace('.', '__'))}", init=value,
                        line=line,
                        column=col)
                    self.global_files[n.upper()] = file
            except StSemanticError as err:
                ctx.report(err, g)

    def _standard_fbs(self) -> None:
        from function_blocks.motion import MOTION_BLOCKS
        from function_blocks.standard import STANDARD_BLOCKS
        axis_ref = self._axis_ref()
        for name, cls in {**STANDARD_BLOCKS, **MOTION_BLOCKS}.items():
            key = name.upper()
            if key in self.library.fb_types or any(p.name.upper() == key for p in self.pous):
                continue
            fb = FbType(name, py_name=f"_std_{key}")
            for pname, port in cls.ports().items():
                kind = port.kind if port.kind != "param" else "input"
                t: StType = Elementary(port.iec_type.value)
                if port.shape:
                    t = ArrayType(t, ((0, port.shape[0] - 1),))
                if name in MOTION_BLOCKS and pname == "Axis":
                    # PLCopen: VAR_IN_OUT Axis : AXIS_REF.
                    t, kind = axis_ref, "inout"
                fb.ports[pname.upper()] = PortInfo(pname, t, kind)
            self.library.fb_types[key] = fb

    def _axis_ref(self) -> StType:
        """The ``AXIS_REF`` structure of the motion blocks (the library's own, if it
        declares one): ``AxisName`` names an axis of the project's ``axes:``."""
        key = "AXIS_REF"
        if key not in self.library.types:
            self.library.types[key] = StructType(
                key, {"AXISNAME": ("AxisName", Elementary("STRING", 80), None)},
                py_name=f"_st_{key}")
        return self.library.types[key]

    def _decl_type(self, init: Any, resolver: TypeResolver, where: Any) -> tuple[StType, Any]:
        """(type, initialiser node) of a declaration's ``init`` part."""
        if isinstance(init, tf.InitializedStructure):
            return resolver.resolve(init.name, where), init
        spec = getattr(init, "spec", None)
        if spec is None:
            raise resolver.ctx.error(unsupported(init, "in a declaration"), where)
        t = wrap_indirection(resolver.resolve(spec, where), getattr(init, "indirection", None))
        params = getattr(spec, "init_parameters", None)
        if isinstance(t, FbType) and params:
            # ``x : FB_X(a, b)``, read by blark as a type with parameters: FB_init's.
            if getattr(init, "value", None) is not None:
                raise resolver.ctx.error("an instance declared with FB_init arguments takes "
                                         "no initial value here", where)
            type_name = getattr(spec.type, "type", spec.type)
            return t, tf.FunctionCall(name=tf.SimpleVariable(name=type_name,
                                                             dereferenced=False),
                                      parameters=list(params), dereferenced=False,
                                      meta=getattr(spec, "meta", None))
        return t, getattr(init, "value", None)

    # -- variables ---------------------------------------------------------------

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
        base = self._pou_nodes[fb.base.name.upper()]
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
            t, value = self._decl_type(decl.init, resolver, decl)
            names = [_var_name(v) for v in decl.variables]
            located = [v for v in decl.variables if getattr(v, "location", None) is not None]
            if located:
                # Not plain memory: ignoring the address would leave it unconnected.
                where = located[0].location
                kind_name = ("IncompleteLocatedVariableDeclarations" if isinstance(
                    where, tf.IncompleteLocation) else "LocatedVariableDeclarations")
                raise ctx.error(f"{_var_name(located[0])} {where}: "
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
                info.const = self.const_value(resolver, t, value, decl)
            ctx.scope[key] = info
            out.append(info)
        return out

    def const_value(self, resolver: TypeResolver, t: StType, value: Any, where: Any) -> Any:
        """The value of the constant initialiser ``value`` of type ``t``."""
        code = resolver.init_code(t, value, where)
        try:
            return eval(code, {"__builtins__": {}, **CONSTANT_NAMES})
        except Exception:
            raise resolver.ctx.error("expected a constant value", where) from None

    def _fb_signature(self, pou: PouNode, ctx: PouContext) -> None:
        ctx.kind = pou.kind
        key = pou.name.upper()
        fb = self.library.fb_types[key]
        variables = self.variables(pou, ctx)
        if isinstance(pou.node, tf.Program):
            self.library.programs[key] = {v.name.upper(): v for v in variables}
        else:  # read from outside as ``fb.local`` (TwinCAT allows reading, not writing)
            self.library.locals_of[key] = {v.name.upper(): v for v in variables
                                           if v.kind in (VarKind.LOCAL, VarKind.CONSTANT)}
        for v in variables:
            if v.kind in (VarKind.INPUT, VarKind.OUTPUT, VarKind.INOUT):
                kind = {VarKind.INPUT: "input", VarKind.OUTPUT: "output",
                        VarKind.INOUT: "inout"}[v.kind]
                fb.ports[v.name.upper()] = PortInfo(v.key, v.type, kind)

    def _function_signature(self, pou: PouNode, ctx: PouContext) -> None:
        ctx.kind = "FUNCTION"
        resolver = TypeResolver(ctx)
        node = pou.node
        result: StType | None = None
        if node.return_type is not None:
            result = resolver.resolve(node.return_type, node)
        sig = FunctionSig(pou.name, result, py_name=f"_fn_{pou.name.upper()}")
        self._signature(pou, ctx, sig)
        comments = " ".join(str(c) for c in (getattr(node.meta, "comments", None) or []))
        m = _PYTHON_PRAGMA.search(comments)
        if m:
            if sig.copied_back:
                raise ctx.error("a FUNCTION supplied in Python cannot have VAR_OUTPUT or "
                                "scalar VAR_IN_OUT", node)
            self.python_functions[sig.py_name] = m.group(1)
        self.library.functions[pou.name.upper()] = sig

    def _signature(self, pou: PouNode, ctx: PouContext, sig: FunctionSig) -> None:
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
        if any(_PARAM_PRAGMA.search(str(c)) for c in (item.meta.comments or [])):
            marked.add(id(item))
    for c in getattr(block.meta, "comments", None) or []:
        if not _PARAM_PRAGMA.search(str(c)):
            continue
        where = (getattr(c, "line", 0) or 0, getattr(c, "column", 0) or 0)
        for item in items:
            if position(item) > where:
                marked.add(id(item))
                break
    return marked


def _pragma_match(node: Any, pragma: re.Pattern[str]) -> re.Match[str] | None:
    """The first comment or pragma blark attached to ``node`` that matches ``pragma``."""
    meta = getattr(node, "meta", None)
    for c in getattr(meta, "comments", None) or []:
        m = pragma.search(str(c))
        if m:
            return m
    return None


def _pragma_value(node: Any, pragma: re.Pattern[str]) -> str | None:
    """The first group of a pragma attached to ``node`` (None: no such pragma)."""
    m = _pragma_match(node, pragma)
    return m.group(1) if m else None


def _has_pragma(node: Any, pragma: re.Pattern[str]) -> bool:
    """Whether a comment or pragma blark attached to ``node`` matches ``pragma``."""
    return _pragma_match(node, pragma) is not None


def _var_name(var: Any) -> str:
    if isinstance(var, tf.DeclaredVariable):
        return str(var.variable.name)
    if isinstance(var, tf.SimpleVariable):
        return str(var.name)
    return str(var)


def port_shape(t: StType) -> tuple[int, ...] | None:
    """Shape of a port of type ``t``; None when ``t`` cannot be a port."""
    if isinstance(t, ArrayType):
        if len(t.bounds) != 1 or port_iec_type(t.elem) is None or (
                isinstance(t.elem, Elementary) and t.elem.is_string):
            return None
        lo, hi = t.bounds[0]
        return (hi - lo + 1,)
    return () if port_iec_type(t) is not None else None
