"""Symbol tables of the ST compiler: the library (types, functions, FB types of all
sources) and the variables of one POU."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from io_config.structured_text.types import EnumType, FbType, StructType, StType


class VarKind(Enum):
    """Which declaration section a variable comes from."""

    INPUT = "VAR_INPUT"
    OUTPUT = "VAR_OUTPUT"
    INOUT = "VAR_IN_OUT"
    LOCAL = "VAR"
    CONSTANT = "VAR CONSTANT"
    TEMP = "VAR_TEMP"
    RESULT = "function result"
    EXTERNAL = "VAR_EXTERNAL"
    INST = "VAR_INST"


@dataclass
class VarInfo:
    """One declared variable of a POU.

    Attributes
    ----------
    name
        As declared (ports keep this spelling in the process image).
    type
        Its ST type.
    kind
        Declaration section.
    key
        Key in the block's ``__dict__`` (FB variables), '' for function locals.
    local
        Python local name used in the generated code.
    port
        The variable is a FunctionBlock port (numpy array when it is an array).
    const
        Folded value of a scalar VAR CONSTANT, inlined where it is read.
    """

    name: str
    type: StType
    kind: VarKind
    key: str
    local: str
    port: bool = False
    param: bool = False
    const: Any = None
    init: Any = None
    line: int = 0
    column: int = 0


@dataclass
class FunctionSig:
    """Signature of a FUNCTION callable from ST (compiled from ST or supplied in Python).

    ``inputs`` keep declaration order (positional calls); ``defaults`` hold Python
    literals of the inputs' initial values.
    """

    name: str
    result: StType | None
    inputs: list[tuple[str, StType]] = field(default_factory=list)
    defaults: dict[str, str] = field(default_factory=dict)
    inouts: set[str] = field(default_factory=set)
    py_name: str = ""
    #: VAR_OUTPUTs and scalar VAR_IN_OUTs: the Python function returns them after its
    #: result, ``(result, *copied_back)``, and the caller stores them.
    copied_back: list[tuple[str, StType]] = field(default_factory=list)


@dataclass
class MethodSig(FunctionSig):
    """A METHOD's signature: a FUNCTION's, plus its owner and access.

    Attributes
    ----------
    owner
        Upper-case name of the FUNCTION_BLOCK (or PROGRAM) it belongs to.
    access
        ``PUBLIC`` (TwinCAT's default), ``PRIVATE``, ``PROTECTED`` or ``INTERNAL``.
    attr
        The Python attribute of the block's class (``m_NAME``).
    inst_vars
        Its ``VAR_INST`` variables (stored in the instance).
    line, column
        Where it is declared.
    """

    owner: str = ""
    access: str = "PUBLIC"
    attr: str = ""
    inst_vars: list[VarInfo] = field(default_factory=list)
    line: int = 0
    column: int = 0
    abstract: bool = False
    final: bool = False


@dataclass
class PropertySig:
    """A PROPERTY of a FUNCTION_BLOCK: its type and its accessors, each a method (GET
    returns the value, SET takes it as its one input, named as the property)."""

    name: str
    type: StType
    owner: str
    access: str = "PUBLIC"
    get: MethodSig | None = None
    set: MethodSig | None = None


@dataclass
class Library:
    """Everything the POUs of a set of sources can name, by upper-case name."""

    types: dict[str, StType] = field(default_factory=dict)
    functions: dict[str, FunctionSig] = field(default_factory=dict)
    fb_types: dict[str, FbType] = field(default_factory=dict)
    constants: dict[str, tuple[StType, Any]] = field(default_factory=dict)
    globals: dict[str, VarInfo] = field(default_factory=dict)
    #: POUs whose declarations have errors: their users report that, not a mismatch.
    broken: set[str] = field(default_factory=set)
    #: The variables of each PROGRAM (``prog.var`` from other POUs), by upper-case names.
    programs: dict[str, dict[str, VarInfo]] = field(default_factory=dict)
    #: The VAR (and VAR CONSTANT) of each FUNCTION_BLOCK, by upper-case names.
    locals_of: dict[str, dict[str, VarInfo]] = field(default_factory=dict)
    #: The METHODs of each FUNCTION_BLOCK (and PROGRAM), by upper-case names.
    methods: dict[str, dict[str, MethodSig]] = field(default_factory=dict)
    #: The PROPERTYs of each FUNCTION_BLOCK (and PROGRAM), by upper-case names.
    properties: dict[str, dict[str, PropertySig]] = field(default_factory=dict)
    #: Library namespaces (upper case): ``TcUnit.FB_TestSuite`` names ``FB_TestSuite``.
    namespaces: set[str] = field(default_factory=set)
    #: The variables of each named GVL (a ``.TcGVL`` file's), by upper-case names;
    #: those of a ``qualified_only`` GVL are in :attr:`globals` as ``GVL.NAME``.
    gvls: dict[str, set[str]] = field(default_factory=dict)

    def local_name(self, name: str) -> str:
        """``name`` without the library namespaces it starts with (``TcUnit.RUN`` ->
        ``RUN``); other dotted names as they are."""
        parts = name.split(".")
        while len(parts) > 1 and parts[0].upper() in self.namespaces:
            parts = parts[1:]
        return ".".join(parts)

    def gvl_key(self, gvl: str, name: str) -> str | None:
        """The key in :attr:`globals` (or :attr:`constants`) of ``GVL.name``; None when
        the GVL has no such variable."""
        names = self.gvls.get(gvl.upper())
        if names is None or name.upper() not in names:
            return None
        qualified = f"{gvl.upper()}.{name.upper()}"
        return qualified if qualified in self.globals or qualified in self.constants \
            else name.upper()

    def enum_value(self, name: str) -> tuple[EnumType, int] | None:
        """An enumeration value named without its type (``RUN``), if exactly one
        enumeration that allows it (not ``qualified_only``) has it."""
        hits = [t for t in self.enums_with(name) if not t.qualified_only]
        return (hits[0], hits[0].values[name]) if len(hits) == 1 else None

    def enums_with(self, name: str) -> list[EnumType]:
        """The enumeration types that have a value ``name`` (upper case)."""
        found = {id(t): t for t in self.types.values()  # an alias is the same type
                 if isinstance(t, EnumType) and name in t.values}
        return list(found.values())

    def struct(self, name: str) -> StructType | None:
        """A struct type by upper-case name."""
        t = self.types.get(name)
        return t if isinstance(t, StructType) else None


def py_local(name: str) -> str:
    """Python local of an ST variable (ST names are case-insensitive)."""
    return f"v_{name.upper()}"


def py_field(name: str) -> str:
    """Python attribute of a struct field."""
    return f"f_{name.upper()}"
