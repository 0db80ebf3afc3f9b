"""The ST compiler's model of IEC types: elementary, arrays, structs, enums, FB types."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from function_blocks.st_runtime.integers import INT_TYPES
from runtime.iec_types import IecType

REAL_NAMES = ("REAL", "LREAL")
BIT_STRINGS = ("BYTE", "WORD", "DWORD", "LWORD")
#: Default length of a STRING without ``(n)``, as in IEC 61131-3 and TwinCAT.
DEFAULT_STRING_LENGTH = 80


@dataclass(frozen=True)
class Elementary:
    """An elementary type, or a literal's generic type ``ANY_INT`` / ``ANY_REAL``."""

    name: str
    length: int = 0  # STRING(n)
    #: Initial value of a derived type (``TYPE MyInt : DINT := 7; END_TYPE``); not part
    #: of the type's identity: a MyInt is a DINT.
    default: Any = field(default=None, compare=False)
    #: Bounds of a subrange type (``INT(0..100)``): its values are the base type's in
    #: the bounds; for every operation it is the base type.
    subrange: tuple[int, int] | None = field(default=None, compare=False)

    @property
    def is_int(self) -> bool:
        """Signed, unsigned and bit-string integers, and integer literals."""
        return self.name in INT_TYPES or self.name == "ANY_INT"

    @property
    def is_real(self) -> bool:
        """REAL, LREAL and real literals."""
        return self.name in REAL_NAMES or self.name == "ANY_REAL"

    @property
    def is_numeric(self) -> bool:
        """Integer or real."""
        return self.is_int or self.is_real

    @property
    def is_bool(self) -> bool:
        """BOOL."""
        return self.name == "BOOL"

    @property
    def is_time(self) -> bool:
        """TIME (and LTIME), held as float seconds."""
        return self.name in ("TIME", "LTIME")

    @property
    def is_string(self) -> bool:
        """STRING and WSTRING."""
        return self.name in ("STRING", "WSTRING")

    @property
    def is_char(self) -> bool:
        """CHAR and WCHAR: one character."""
        return self.name in ("CHAR", "WCHAR")

    @property
    def bits(self) -> int:
        """Width of an integer type (64 for a literal)."""
        return INT_TYPES.get(self.name, (64, True))[0]

    @property
    def signed(self) -> bool:
        """Two's complement integer."""
        return INT_TYPES.get(self.name, (64, True))[1]

    def __str__(self) -> str:
        if self.subrange is not None:
            return f"{self.name}({self.subrange[0]}..{self.subrange[1]})"
        return f"{self.name}({self.length})" if self.is_string and self.length else self.name


@dataclass(frozen=True)
class ArrayType:
    """``ARRAY[lo..hi, ...] OF elem``."""

    elem: StType
    bounds: tuple[tuple[int, int], ...]
    #: ``ARRAY[*]`` (a VAR_IN_OUT of a FUNCTION or METHOD): the bounds are the caller's
    #: array's, known at run time (``bounds`` only counts the dimensions).
    open: bool = False
    #: The initialiser of an array TYPE (``TYPE T : ARRAY[0..2] OF INT := [1, 2, 3];``),
    #: a variable's when its declaration has none.
    default: Any = field(default=None, compare=False)

    def __str__(self) -> str:
        if self.open:
            return f"ARRAY[{', '.join('*' for _ in self.bounds)}] OF {self.elem}"
        dims = ", ".join(f"{lo}..{hi}" for lo, hi in self.bounds)
        return f"ARRAY[{dims}] OF {self.elem}"


@dataclass(eq=False)
class StructType:
    """A ``STRUCT`` type; fields keep their declaration order."""

    name: str
    fields: dict[str, tuple[str, StType, Any]] = field(default_factory=dict)
    py_name: str = ""
    #: A generic input (``ANY_NUM``, ...): the ``__SYSTEM.AnyType`` its caller builds.
    generic: str = ""
    #: A ``UNION``: its fields overlay one another at offset 0 of one byte image.
    union: bool = False
    #: The largest member alignment of ``{attribute 'pack_mode'}`` (0: the default).
    pack: int = 0

    def __str__(self) -> str:
        return self.name


@dataclass(eq=False)
class EnumType:
    """An enumeration; values by upper-case name.

    ``base`` is the integer type that holds its values (TwinCAT's ``(a, b) DINT``;
    INT when not given): an enumeration value is converted to it where an integer is
    expected. ``strict`` (``{attribute 'strict'}``) refuses that, as TwinCAT does;
    ``qualified_only`` (``{attribute 'qualified_only'}``) values are named ``E.Value``
    only.
    """

    name: str
    values: dict[str, int] = field(default_factory=dict)
    default: int | None = None  # ``TYPE E : (a, b) := b; END_TYPE``
    base: Elementary = field(default_factory=lambda: Elementary("INT"))
    strict: bool = False
    qualified_only: bool = False

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class PortInfo:
    """One input, output or in-out of an FB type or function, as callers see it."""

    name: str
    type: StType
    kind: str  # "input", "output", "inout"


@dataclass(eq=False)
class FbType:
    """A function block type: one compiled from ST or a Python block (TON, ...)."""

    name: str
    ports: dict[str, PortInfo] = field(default_factory=dict)
    py_name: str = ""
    #: The block it EXTENDS, and whether it is ABSTRACT (no instances) or FINAL (no
    #: block extends it).
    base: FbType | None = None
    abstract: bool = False
    final: bool = False
    #: The interfaces it IMPLEMENTS (its base's are its too).
    interfaces: list[InterfaceType] = field(default_factory=list)

    def __str__(self) -> str:
        return self.name

    def implements(self, key: str) -> bool:
        """Whether this block, or a block it extends, implements the interface ``key``
        (upper case) or one that extends it."""
        fb: FbType | None = self
        while fb is not None:
            if any(i.extends(key) for i in fb.interfaces):
                return True
            fb = fb.base
        return False

    def derives_from(self, key: str) -> bool:
        """Whether this block is the block ``key`` (upper case) or extends it, directly
        or through others."""
        fb: FbType | None = self
        while fb is not None:
            if fb.name.upper() == key:
                return True
            fb = fb.base
        return False


@dataclass(eq=False)
class InterfaceType:
    """An INTERFACE: a variable of the type holds an instance of a block that
    implements it, or nothing (0); its methods and properties are in the library's
    tables under its name."""

    name: str
    bases: list[InterfaceType] = field(default_factory=list)

    def __str__(self) -> str:
        return self.name

    def extends(self, key: str) -> bool:
        """Whether this interface is ``key`` (upper case) or extends it."""
        return self.name.upper() == key or any(b.extends(key) for b in self.bases)


@dataclass(frozen=True)
class PointerType:
    """``POINTER TO target`` (``reference``: ``REFERENCE TO target``): a handle of a
    location (see :mod:`function_blocks.st_runtime.pointers`), or 0."""

    target: StType
    reference: bool = False

    def __str__(self) -> str:
        return f"{'REFERENCE' if self.reference else 'POINTER'} TO {self.target}"


StType = (Elementary | ArrayType | StructType | EnumType | FbType | InterfaceType
          | PointerType)

BOOL = Elementary("BOOL")
ANY_INT = Elementary("ANY_INT")
ANY_REAL = Elementary("ANY_REAL")
LREAL = Elementary("LREAL")
REAL = Elementary("REAL")
TIME = Elementary("TIME")
DINT = Elementary("DINT")
STRING = Elementary("STRING", DEFAULT_STRING_LENGTH)
#: A STRING of unknown length (a string function's result): storing it truncates it to
#: the target's declared length.
STRING_VALUE = Elementary("STRING")

#: ST elementary type -> process-image type of a port of that type.
PORT_TYPES: dict[str, IecType] = {t.value: t for t in IecType}
PORT_TYPES.update({"LWORD": IecType.ULINT, "LTIME": IecType.TIME, "WSTRING": IecType.STRING,
                   "DATE": IecType.UDINT, "DT": IecType.UDINT, "TOD": IecType.UDINT})

ELEMENTARY_NAMES = frozenset(
    [*INT_TYPES, "BOOL", "REAL", "LREAL", "TIME", "LTIME", "STRING", "WSTRING", "CHAR",
     "WCHAR"]
)
#: Long spellings of the calendar types; TwinCAT's BIT (a struct or FB member of one
#: bit) is a BOOL of its own byte here: consecutive BITs are not packed into one byte.
TYPE_ALIASES = {"DATE_AND_TIME": "DT", "TIME_OF_DAY": "TOD", "BIT": "BOOL"}


def port_iec_type(t: StType) -> IecType | None:
    """The process-image type of a port, or None when the type cannot be a port."""
    if isinstance(t, EnumType):
        return PORT_TYPES.get(t.base.name)
    if isinstance(t, Elementary):
        return PORT_TYPES.get(t.name)
    return None


def default_value(t: StType) -> Any:
    """The IEC initial value of a scalar type (0, 0.0, FALSE, '', '$00', T#0s; no
    instance for an interface)."""
    if isinstance(t, InterfaceType):
        return None
    if isinstance(t, PointerType):
        return 0  # no location: TwinCAT's null pointer
    if isinstance(t, EnumType):
        if t.default is not None:
            return t.default
        return next(iter(t.values.values()), 0)  # IEC: the first value listed
    if isinstance(t, Elementary):
        if t.default is not None:
            return t.default
        if t.is_bool:
            return False
        if t.is_string:
            return ""
        if t.is_char:
            return "\x00"
        if t.is_real or t.is_time:
            return 0.0
        return 0
    raise TypeError(f"no scalar default for {t}")


def is_scalar(t: StType) -> bool:
    """Elementary, enumeration or interface (a reference): held in a Python local,
    copied on assignment."""
    return isinstance(t, (Elementary, EnumType, InterfaceType, PointerType))
