"""The signatures of the OOP members of pass 1: each METHOD with its block (or
interface), each PROPERTY with its GET and SET accessors (each a method)."""

from __future__ import annotations

from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.declared_variables import VariableDeclarations
from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.inheritance import flags
from io_config.structured_text.lifecycle import lifecycle_problem
from io_config.structured_text.methods import MethodNode, access_of
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pou_nodes import PouNode, method_pou
from io_config.structured_text.properties import ACCESSOR_ATTR
from io_config.structured_text.symbols import Library, MethodSig, PropertySig, VarKind
from io_config.structured_text.types import FbType, InterfaceType


class MemberSignatures:
    """Registers the METHODs and PROPERTYs of a library's blocks and interfaces."""

    def __init__(self, library: Library, diag: StDiagnostics,
                 declarations: VariableDeclarations) -> None:
        self.library = library
        self.diag = diag
        self.declarations = declarations
        #: The POUs by name (upper case): a member's block.
        self.pou_nodes: dict[str, PouNode] = {}
        #: The GET and SET of every property, each compiled as a method.
        self.accessors: list[tuple[MethodNode, MethodSig]] = []

    def register(self, methods: list[MethodNode], properties: list[MethodNode],
                 pou_nodes: dict[str, PouNode]) -> None:
        """Register the signatures of ``methods`` and ``properties`` (every block's
        signature is known)."""
        self.pou_nodes = pou_nodes
        for method in methods:
            self._method_signature(method)
        for prop in properties:
            self._property_signature(prop)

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
        owner = self.pou_nodes.get(method.owner)
        if owner is not None and owner.file != method.file:
            # Its code is part of the block's class, whose lines name the block's file.
            self.diag.add(method.file, line, col, f"{what} {fb.name}.{method.name}: it "
                          f"must be in the file of {fb.name} ({owner.file})")
            return None
        return fb

    def _method_signature(self, method: MethodNode) -> None:
        """Register the signature of ``method`` with its block's methods."""
        ctx = PouContext(self.library, self.diag, method.file, method.name, "METHOD")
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
            shim = method_pou(method)
            self.declarations.signature(shim, ctx, sig)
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
        ctx = PouContext(self.library, self.diag, prop_node.file, prop_node.name,
                         "METHOD")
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
            own = PouContext(self.library, self.diag, prop_node.file, prop_node.name,
                         "METHOD")
            for v in self.declarations.variables(method_pou(accessor), own):
                if v.kind not in (VarKind.LOCAL, VarKind.TEMP, VarKind.CONSTANT):
                    self.diag.add(prop_node.file, v.line, v.column, f"the {kind} of "
                                  f"PROPERTY {prop_node.name} declares {v.kind.value} "
                                  f"{v.name}: an accessor has VAR sections only")
                    self.library.broken.add(prop_node.owner)
            setattr(prop, kind.lower(), sig)
            self.accessors.append((accessor, sig))
        self.library.properties.setdefault(prop_node.owner, {})[key] = prop
