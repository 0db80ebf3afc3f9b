"""Pass 1 of the ST compiler: index the symbols and resolve the types.

Every TYPE, VAR_GLOBAL, FUNCTION_BLOCK, PROGRAM and FUNCTION of a set of parsed sources
gets its entry in one :class:`~io_config.structured_text.symbols.Library` (types with
their initial values, FB ports, function signatures, global constants) before any body
is compiled, so that a POU may use what a later file declares. Problems are reported to
the diagnostics with their position and the POU is marked broken; the other POUs go on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from blark import transform as tf

from io_config.structured_text.any_inputs import register as register_system_types
from io_config.structured_text.construct_names import unsupported
from io_config.structured_text.declaration_values import declared_type
from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.declared_variables import VariableDeclarations
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.grammar_nodes import PropertyWithAccessors
from io_config.structured_text.inheritance import link_bases, merge_members
from io_config.structured_text.interfaces import check_implements, link_interfaces
from io_config.structured_text.member_signatures import MemberSignatures
from io_config.structured_text.methods import MethodNode, action_node, method_name
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pou_nodes import PouNode, method_pou
from io_config.structured_text.pragmas import PYTHON_PRAGMA, QUALIFIED_PRAGMA, has_pragma
from io_config.structured_text.source import StSource
from io_config.structured_text.symbols import (
    FunctionSig,
    Library,
    MethodSig,
    VarInfo,
    VarKind,
    py_field,
)
from io_config.structured_text.type_declarations import TypeDeclarations
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    FbType,
    InterfaceType,
    PortInfo,
    StructType,
    StType,
    is_scalar,
)


class SymbolIndex:
    """The symbols of all POUs of a set of parsed sources (pass 1): it reads the
    sources and registers the POUs, globals and standard blocks; its parts declare
    the TYPEs (:class:`TypeDeclarations`), the variables (:class:`VariableDeclarations`)
    and the members (:class:`MemberSignatures`)."""

    def __init__(self, sources: list[StSource], diag: StDiagnostics) -> None:
        self.sources = sources
        self.diag = diag
        self.library = Library()
        register_system_types(self.library)  # a declaration may name __SYSTEM.TYPE_CLASS
        self.pous: list[PouNode] = []
        self.python_functions: dict[str, str] = {}
        self.global_files: dict[str, str] = {}
        self.types = TypeDeclarations(self.library, diag)
        self.declarations = VariableDeclarations(self.library, diag)
        self.members = MemberSignatures(self.library, diag, self.declarations)
        self.methods: list[MethodNode] = []
        self.interfaces: list[tuple[str, Any, str]] = []
        self._pou_nodes: dict[str, PouNode] = {}
        self.properties: list[MethodNode] = []
        #: The GET and SET of every property, each compiled as a method.
        self.accessors: list[tuple[MethodNode, MethodSig]] = self.members.accessors

    def collect(self) -> None:
        """Register every type, constant, FB type and function signature."""
        global_nodes: list[tuple[Any, str]] = []
        for src in self.sources:
            owner = ""  # the last FUNCTION_BLOCK or PROGRAM: a METHOD after it is its
            for item in src.items:
                if isinstance(item, tf.DataTypeDeclaration):
                    self.types.add(item, src.path)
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
        self.types.resolve()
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
        self.declarations.pou_nodes = self._pou_nodes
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
        self.members.register(self.methods, self.properties, self._pou_nodes)
        link_interfaces(self.library, self.interfaces, self.diag)
        merge_members(self.library, order, {p.name.upper(): (p.node, p.file)
                                            for p in blocks}, self.diag)
        check_implements(self.library, [(p.name, p.node, p.file) for p in self.pous
                                        if p.kind == "FUNCTION_BLOCK"], self.diag)
        for item, file in global_nodes:
            self._globals(item, file)
        self.declarations.globals_known = True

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

    def method_pou(self, method: MethodNode) -> PouNode:
        """A METHOD as a POU of its own, for :meth:`variables`."""
        return method_pou(method)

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

    def _globals(self, item: Any, file: str, scalars_only: bool = False) -> None:
        ctx = self.ctx(file)
        resolver = TypeResolver(ctx)
        constant = item.attrs is not None and "constant" in str(item.attrs).lower()
        gvl = (item.name or (Path(file).stem if file.endswith(".TcGVL") else "")).upper()
        # A qualified_only GVL's variables are reached as GVL.name only.
        prefix = f"{gvl}." if gvl and has_pragma(item, QUALIFIED_PRAGMA) else ""
        for g in item.items:
            names = [str(v) for v in g.spec.variables]
            if gvl:
                self.library.gvls.setdefault(gvl, set()).update(n.upper() for n in names)
            names = [f"{prefix}{n}" for n in names]
            try:
                if scalars_only:
                    try:
                        t, value = declared_type(g.init, resolver, g)
                    except StSemanticError:
                        continue  # a type not known yet: the second pass has it
                else:
                    if all(n.upper() in self.library.constants for n in names):
                        continue
                    t, value = declared_type(g.init, resolver, g)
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

    def variables(self, pou: PouNode, ctx: PouContext) -> list[VarInfo]:
        """The variables ``pou`` declares, in ``ctx``'s scope (see
        :meth:`VariableDeclarations.variables`)."""
        return self.declarations.variables(pou, ctx)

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
        self.declarations.signature(pou, ctx, sig)
        comments = " ".join(str(c) for c in (getattr(node.meta, "comments", None) or []))
        m = PYTHON_PRAGMA.search(comments)
        if m:
            if sig.copied_back:
                raise ctx.error("a FUNCTION supplied in Python cannot have VAR_OUTPUT or "
                                "scalar VAR_IN_OUT", node)
            self.python_functions[sig.py_name] = m.group(1)
        self.library.functions[pou.name.upper()] = sig
