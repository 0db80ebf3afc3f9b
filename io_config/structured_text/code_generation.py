"""Pass 2 of the ST compiler: generate the Python of every STRUCT, POU and global.

A FUNCTION_BLOCK becomes a :class:`~function_blocks.st_runtime.st_block.StFunctionBlock`
subclass: VAR_INPUT / VAR_OUTPUT of process-image types are its ports (an input
marked ``{attribute 'parameter'}`` is a parameter), everything else lives in the
instance's ``__dict__``. Its ``call`` copies the variables it uses into Python locals,
runs the compiled body and writes back the scalars it assigned, so an ST block costs
about what a hand-written one does. A FUNCTION becomes a Python function of
``(ctx, inputs...)``; a STRUCT a class with ``__slots__``. The bodies are compiled by
:mod:`~io_config.structured_text.statements` and
:mod:`~io_config.structured_text.expressions` against the index of pass 1
(:mod:`~io_config.structured_text.symbol_index`).
"""

from __future__ import annotations

import keyword
from dataclasses import dataclass, field
from typing import Any

from blark import transform as tf

from io_config.structured_text.checked_store_code import (
    RANGE_CHECK_POUS,
    checked_store,
    without_range_checks,
)
from io_config.structured_text.declarations import TypeResolver, unbracketed_pairs
from io_config.structured_text.declared_variables import port_shape
from io_config.structured_text.errors import StSemanticError
from io_config.structured_text.expressions import ExpressionCompiler
from io_config.structured_text.interfaces import implemented, interface_value
from io_config.structured_text.lifecycle import REQUIRED, exit_calls, init_arguments, init_calls
from io_config.structured_text.method_code import local_lines, method_lines
from io_config.structured_text.methods import calls_this, in_place, is_in_place
from io_config.structured_text.open_arrays import prologue_lines
from io_config.structured_text.pointer_code import cell_lines, uses_addresses
from io_config.structured_text.pointer_layout import sizeof
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.pou_nodes import PouNode
from io_config.structured_text.statements import Line, StatementCompiler
from io_config.structured_text.symbol_index import SymbolIndex
from io_config.structured_text.symbols import (
    MethodSig,
    VarInfo,
    VarKind,
    py_field,
    py_local,
)
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import (
    ArrayType,
    Elementary,
    FbType,
    InterfaceType,
    StructType,
    StType,
    is_scalar,
    port_iec_type,
)


@dataclass
class PouCode:
    """Generated lines of one POU, in module order."""

    name: str
    kind: str
    file: str
    lines: list[Line] = field(default_factory=list)


#: The suffixes of TwinCAT 3 project files, whose code follows TwinCAT where it
#: differs from IEC 61131-3 (subrange checks).
TWINCAT_SUFFIXES = (".TcPOU", ".TcDUT", ".TcGVL", ".TcIO")


class CodeGenerator:
    """Generates the code of every STRUCT, POU and global of an index (pass 2)."""

    def __init__(self, index: SymbolIndex) -> None:
        self.index = index
        self.codes: list[PouCode] = []
        self.std_used: set[str] = set()

    def generate(self) -> None:
        """Generate the code of every struct and POU."""
        for t in list(self.index.library.types.values()):
            if isinstance(t, StructType) and t.py_name:
                self.codes.append(self._struct_code(t))
        for pou in self.index.pous:
            if pou.name.upper() not in self.index.library.fb_types and \
                    pou.name.upper() not in self.index.library.functions:
                continue  # its signature failed; reported
            ctx = self.index.ctx(pou.file, pou.kind, pou.name)
            try:
                if pou.kind == "FUNCTION_BLOCK":
                    self.codes.append(self._fb_code(pou, ctx))
                elif self.index.library.functions[pou.name.upper()].py_name in \
                        self.index.python_functions:
                    continue
                else:
                    self.codes.append(self._function_code(pou, ctx))
            except StSemanticError as err:
                ctx.report(err, pou.node)
        if self.index.library.globals:
            self.codes.append(self._globals_code())
        if not any(k in self.index.library.functions for k in RANGE_CHECK_POUS):
            for code in self.codes:
                if code.file.endswith(TWINCAT_SUFFIXES):
                    code.lines = without_range_checks(code.lines)

    def _globals_code(self) -> PouCode:
        code = PouCode("VAR_GLOBAL", "GLOBALS", "")
        for key, v in self.index.library.globals.items():
            ctx = self.index.ctx(self.index.global_files.get(key, ""))
            resolver = TypeResolver(ctx)
            try:
                code.lines.append((0, f"{v.local} = {self._init_code(v, resolver, ctx)}",
                                   v.line))
            except StSemanticError as err:
                ctx.report(err, v)
        return code

    def _union_code(self, t: StructType) -> PouCode:
        """A UNION's class: one byte image, ``raw``, that its members overlay."""
        code = PouCode(t.name, "UNION", "")
        size = sizeof(t)
        code.lines.extend([
            (0, f"class {t.py_name}:", 0),
            (1, "__slots__ = ('raw',)", 0),
            (1, "def __init__(self):", 0),
            (2, f"self.raw = bytearray({size})", 0),
            (1, "def assign(self, other):", 0),
            (2, "self.raw[:] = other.raw", 0),
            (2, "return None", 0),
            (1, "def __eq__(self, other):", 0),
            (2, "return self.raw == other.raw", 0),
            (1, "def __repr__(self):", 0),
            (2, f"return '{t.name}(' + self.raw.hex() + ')'", 0),
        ])
        return code

    def _struct_code(self, t: StructType) -> PouCode:
        if t.union:
            return self._union_code(t)
        code = PouCode(t.name, "STRUCT", "")
        ctx = self.index.ctx("")
        resolver = TypeResolver(ctx)
        lines = code.lines
        names = [py_field(k) for k in t.fields]
        lines.append((0, f"class {t.py_name}:", 0))
        lines.append((1, f"__slots__ = {tuple(names)!r}", 0))
        lines.append((1, "def __init__(self):", 0))
        for k, (_, ft, value) in t.fields.items():
            try:
                init = (resolver.init_code(ft, value, None) if not isinstance(ft, FbType)
                        else f"{ft.py_name}({k!r})")
            except StSemanticError:
                init = "None"
            lines.append((2, f"self.{py_field(k)} = {init}", 0))
        if not t.fields:
            lines.append((2, "pass", 0))
        lines.append((1, "@classmethod", 0))
        lines.append((1, "def make(cls, **fields):", 0))
        lines.append((2, "obj = cls()", 0))
        lines.append((2, "for k, v in fields.items(): setattr(obj, k, v)", 0))
        lines.append((2, "return obj", 0))
        lines.append((1, "def assign(self, other):", 0))
        for k, (_, ft, _) in t.fields.items():
            src = f"other.{py_field(k)}"
            if not is_scalar(ft):
                src = f"_copy.deepcopy({src})"
            lines.append((2, f"self.{py_field(k)} = {src}", 0))
        lines.append((2, "return None", 0))
        lines.append((1, "def __repr__(self):", 0))
        lines.append((2, f"return '{t.name}(' + ', '.join(f'{{k[2:]}}={{getattr(self, k)!r}}'"
                      " for k in self.__slots__) + ')'", 0))
        return code

    def _fb_code(self, pou: PouNode, ctx: PouContext) -> PouCode:
        variables = self.index.variables(pou, ctx)
        key = pou.name.upper()
        methods = self.index.library.methods.get(key, {})
        ctx.this = self.index.library.fb_types[key]
        ctx.this_vars = {v.name.upper(): v for v in variables if v.kind is not VarKind.TEMP}
        properties = self.index.library.properties.get(key, {})
        if calls_this(pou.node.body, methods, properties, bool(methods or properties)) or \
                uses_addresses(pou.node.body):
            # What its methods change is what the body reads next; a pointer to one of
            # its variables stays valid between cycles.
            in_place(variables)
        code = PouCode(pou.name, pou.kind, pou.file)
        line0 = position(pou.node)[0]
        exprs = ExpressionCompiler(ctx)
        body = StatementCompiler(ctx, exprs, "return")
        body.block(pou.node.body, 3)
        resolver = TypeResolver(ctx)
        py = f"_fb_{pou.name.upper()}"
        L = code.lines
        program = isinstance(pou.node, tf.Program)
        base = ctx.this.base
        parent = base.py_name if base is not None else (
            "_StProgram" if program else "_StFunctionBlock")
        L.append((0, f"class {py}({parent}):", line0))
        L.append((1, f"st_pou = {pou.name!r}", line0))
        if program:
            L.append((1, "st_instance = None", line0))
        L.append((1, f"st_file = {pou.file!r}", line0))
        L.append((1, f"st_line = {line0}", line0))
        queried = implemented(ctx.this)
        if queried:  # what __QUERYINTERFACE finds in an instance
            L.append((1, f"st_interfaces = frozenset({queried!r})", line0))
        stored = [v for v in variables if v.kind is not VarKind.TEMP and v.const is None
                  and v.key] + [v for sig in methods.values() for v in sig.inst_vars]
        # What ``a := b`` copies (:func:`~function_blocks.st_runtime.st_block.copy_instance`).
        L.append((1, f"st_variables = {tuple(v.key for v in stored)!r}", line0))
        embedded = [v.key for v in stored if not is_scalar(v.type) and v.kind is not
                    VarKind.INOUT]
        L.append((1, f"st_embedded = frozenset({embedded!r})", line0))
        late_ports = []
        for v in variables:
            if v.port and keyword.iskeyword(v.name):
                late_ports.append(v)  # ``in``: not a name a class body can bind
            elif v.port:
                try:
                    L.append((1, f"{v.name} = {self._port_decl(v, resolver, ctx)}", v.line))
                except StSemanticError as err:
                    ctx.report(err, v)
        L.append((1, "def st_init(self):", line0))
        L.append((2, "_d = self.__dict__", line0))
        # An interface initialised with an instance of the block: after every instance.
        for v in sorted(variables, key=lambda v: isinstance(v.type, InterfaceType)
                        and v.init is not None):
            if v.port or v.const is not None:
                continue
            try:
                L.append((2, f"_d[{v.key!r}] = {self._init_code(v, resolver, ctx)}", v.line))
            except StSemanticError as err:
                ctx.report(err, v)
        for sig in methods.values():
            for v in sig.inst_vars:  # VAR_INST: kept in the instance between calls
                try:
                    L.append((2, f"_d[{v.key!r}] = {self._init_code(v, resolver, ctx)}",
                              v.line))
                except StSemanticError as err:
                    ctx.report(err, v)
        for call in init_calls(self.index.library, ctx.this):  # FB_init, bases first
            L.append((2, call, line0))
        L.append((2, "return None", line0))
        exits = exit_calls(self.index.library, ctx.this)
        if exits:
            L.append((1, "def st_exit(self):", line0))  # FB_exit, before a cold start
            L.extend((2, call, line0) for call in exits)
        L.append((1, "def call(self, ctx):", line0))
        L.append((2, "_d = self.__dict__", line0))
        used = [v for v in variables if v.name.upper() in ctx.used and v.const is None
                and not is_in_place(v)]
        checked: list[Line] = []
        for v in used:
            if v.kind is VarKind.TEMP:  # starts at its initial value on every call
                L.append((2, f"{v.local} = {self._init_code(v, resolver, ctx)}", v.line))
                continue
            src = f"_d[{v.key!r}]"
            if v.port and isinstance(v.type, Elementary) and v.type.is_int:
                src = f"int({src})"
                if v.type.subrange is not None:
                    # A wired input of a subrange type is checked like any other store
                    # (inside the try: the failure names the ST line).
                    check = checked_store(src, v.type, None, None, None)
                    checked.append((3, f"{v.local} = {check}", v.line))
            L.append((2, f"{v.local} = {src}", v.line))
        L.extend(cell_lines(ctx, 2, line0))
        L.append((2, "try:", line0))
        L.extend(checked)
        L.extend(body.lines)
        L.append((2, "except _StRuntimeError:", line0))
        L.append((3, "raise", line0))
        L.append((2, "except Exception as _err:", line0))
        L.append((3, "raise _rt_st_error(_err, _FILE, _LINES) from _err", line0))
        back = [v for v in variables if v.name.upper() in ctx.assigned and is_scalar(v.type)
                and v.kind is not VarKind.TEMP and not is_in_place(v)]
        if back:
            L.append((2, "finally:", line0))
            for v in back:
                L.append((3, f"_d[{v.key!r}] = {v.local}", v.line))
        for method in self.index.methods:
            if method.owner == key and method.name.upper() in methods:
                L.extend(method_lines(self.index, pou, method, methods[method.name.upper()],
                                      self._init_code))
        for accessor, sig in self.index.accessors:  # the GET and SET of its properties
            if accessor.owner == key:
                L.extend(method_lines(self.index, pou, accessor, sig, self._init_code))
        L.append((0, f"{py}.__name__ = {py}.__qualname__ = {pou.name!r}", line0))
        for v in late_ports:
            port = f"_p_{v.name}"
            L.append((0, f"{port} = {self._port_decl(v, resolver, ctx)}", v.line))
            L.append((0, f"setattr({py}, {v.name!r}, {port})", v.line))
            L.append((0, f"{port}.__set_name__({py}, {v.name!r})", v.line))
        return code

    def _port_decl(self, v: VarInfo, resolver: TypeResolver, ctx: PouContext) -> str:
        shape = port_shape(v.type)
        elem = v.type.elem if isinstance(v.type, ArrayType) else v.type
        iec = port_iec_type(elem)
        assert iec is not None and shape is not None
        cls = "_Output" if v.kind is VarKind.OUTPUT else ("_Param" if v.param else "_Input")
        args = [f"_IecType.{iec.name}"]
        if shape:
            args.append(f"shape={shape!r}")
        if v.init is not None:
            args.append(f"default={resolver.init_code(v.type, v.init, None)}")
        elif not shape:
            args.append(f"default={resolver.init_code(v.type, None, None)}")
        return f"{cls}({', '.join(args)})"

    def _init_code(self, v: VarInfo, resolver: TypeResolver, ctx: PouContext) -> str:
        t = v.type
        if isinstance(t, InterfaceType) and v.init is not None:
            return self._init_value(t, v.init, resolver, ctx)
        if isinstance(t, FbType):
            return self._instance_code(t, v.name, v.init, resolver, ctx)
        if isinstance(t, ArrayType) and isinstance(t.elem, FbType):
            n = 1
            for lo, hi in t.bounds:
                n *= hi - lo + 1
            if len(t.bounds) != 1:
                raise ctx.error("multi-dimensional arrays of FB instances are not supported")
            return f"[{t.elem.py_name}({v.name!r}) for _ in range({n})]"
        return resolver.init_code(t, v.init, None)

    def _instance_code(self, t: FbType, name: str, init: Any, resolver: TypeResolver,
                       ctx: PouContext) -> str:
        if t.py_name.startswith("_std_"):
            self.std_used.add(t.name)
        make = f"{t.py_name}({name!r})"
        params = []
        elements = []
        fb_init = init_arguments(self.index.library, t)
        if isinstance(init, tf.FunctionCall) and fb_init is not None:
            return self._fb_init_instance(t, name, init, fb_init, resolver, ctx)
        if isinstance(init, tf.InitializedStructure):  # ``t : TON := (IN := TRUE, ...)``
            init = init.init
        if isinstance(init, tf.FunctionCall):
            params = list(init.parameters)
        elif isinstance(init, tf.StructureInitialization):
            elements = list(init.elements)
        elif init is not None:
            raise ctx.error(f"expected the inputs of {t.name} as (Name := value, ...)",
                            init)
        sets = []
        for p in params:
            if p.name is None:
                raise ctx.error("instance initialisers need formal arguments", init)
            port = t.ports.get(str(p.name.name).upper())
            if port is None:
                raise ctx.error(f"{t.name} has no input {str(p.name.name)!r}", init)
            sets.append((port.name, resolver.init_code(port.type, p.value, init)))
        pairs = [pair for el in elements for pair in unbracketed_pairs(el.name, el.value)]
        for el_name, el_value in pairs:
            port = t.ports.get(str(el_name).upper())
            if port is None:
                raise ctx.error(f"{t.name} has no input {str(el_name)!r}", init)
            sets.append((port.name, resolver.init_code(port.type, el_value, init)))
        if not sets:
            return make
        assigns = ", ".join(f"({k!r}, {val})" for k, val in sets)
        return f"_with_inputs({make}, [{assigns}])"

    def _fb_init_instance(self, t: FbType, name: str, init: Any, fb_init: MethodSig,
                          resolver: TypeResolver, ctx: PouContext) -> str:
        """``x : FB_X(a, b);`` or ``x : FB_X(iName := a);``: an instance whose FB_init
        gets these arguments after ``bInitRetains, bInCopyCode``."""
        inputs = fb_init.inputs[len(REQUIRED["FB_INIT"]):]
        params = list(init.parameters)
        if len(params) > len(inputs):
            raise ctx.error(f"FB_init of {t.name} takes {len(inputs)} argument(s), found "
                            f"{len(params)}", init)
        given: dict[str, Any] = {}
        for k, p in enumerate(params):
            if p.name is None:
                given[inputs[k][0].upper()] = p.value
                continue
            pname = str(p.name.name).upper()
            if pname not in {n.upper() for n, _ in inputs}:
                raise ctx.error(f"FB_init of {t.name} has no input {str(p.name.name)!r}",
                                init)
            given[pname] = p.value
        args = []
        for n, it in inputs:
            value = given.get(n.upper())
            args.append(fb_init.defaults[n] if value is None else
                        self._init_value(it, value, resolver, ctx))
        return f"_rt_with_init_args({t.py_name}, {name!r}, ({''.join(a + ', ' for a in args)}))"

    def _init_value(self, t: StType, node: Any, resolver: TypeResolver,
                    ctx: PouContext) -> str:
        """An initial value that may name an FB instance of the block being made (an
        interface initialised with it, an FB_init argument): that instance, made
        before; else a constant."""
        if isinstance(node, tf.SimpleVariable) and not node.dereferenced and isinstance(
                t, InterfaceType):
            var = ctx.this_vars.get(str(node.name).upper())
            if var is not None and var.key and isinstance(var.type, FbType):
                return interface_value(ctx, Expr(f"_d[{var.key!r}]", var.type), t, node)
            glob = ctx.library.globals.get(str(node.name).upper())
            if var is None and glob is not None:
                return interface_value(ctx, Expr(glob.local, glob.type), t, node)
        return resolver.init_code(t, node, node)

    def _function_code(self, pou: PouNode, ctx: PouContext) -> PouCode:
        sig = self.index.library.functions[pou.name.upper()]
        variables = self.index.variables(pou, ctx)
        key = pou.name.upper()
        result_local = py_local(pou.name)
        if sig.result is not None:
            ctx.scope[key] = VarInfo(pou.name, sig.result, VarKind.RESULT, "", result_local)
        resolver = TypeResolver(ctx)
        exprs = ExpressionCompiler(ctx)
        ret = f"return {result_local}" if sig.result is not None else "return None"
        if sig.copied_back:
            returned = [result_local if sig.result is not None else "None",
                        *(py_local(n) for n, _ in sig.copied_back)]
            ret = f"return ({', '.join(returned)})"
        body = StatementCompiler(ctx, exprs, ret)
        body.block(pou.node.body, 2)
        code = PouCode(pou.name, "FUNCTION", pou.file)
        line0 = position(pou.node)[0]
        L = code.lines
        params = ", ".join(["ctx", *(py_local(n) for n, _ in sig.inputs)])
        L.append((0, f"def {sig.py_name}({params}):", line0))
        L.extend(local_lines(sig.result, result_local, pou.name, pou.node, variables, 1,
                             resolver, ctx, self._init_code))
        L.extend(prologue_lines(variables, 1))
        L.extend(cell_lines(ctx, 1, line0))
        L.append((1, "try:", line0))
        L.extend(body.lines)
        L.append((1, "except _StRuntimeError:", line0))
        L.append((2, "raise", line0))
        L.append((1, "except Exception as _err:", line0))
        L.append((2, "raise _rt_st_error(_err, _FILE, _LINES) from _err", line0))
        L.append((1, ret, line0))
        return code
