"""The reference: a slow, direct evaluator of typed ST, written from IEC 61131-3 and
TwinCAT's register rule, sharing no code with the compiler.

Rules, each implemented once below:

* **Integers** are Python ints. An operation is computed exactly and wrapped to the
  64-bit register of its static type (unsigned for ULINT/LWORD, signed otherwise), not to
  its operands' width: TwinCAT computes in the register width. A value is narrowed to a
  type (two's complement) only when it is stored in a variable, passed to a typed input
  (the standard functions' inputs: MIN, MAX, LIMIT, SEL, MUX at their common type, the
  ``IN`` of a shift at its own type, ``S`` of ``S_TO_T``) or converted (``*_TO_T``).
* A user FUNCTION's input of type ``T`` (``F_T`` of the test's prelude) narrows too.
* The **static type** of a binary integer operation is the wider operand's; a signed
  and an unsigned type of one width give the next wider signed type (LINT and ULINT:
  ULINT); an untyped literal takes the other operand's type.
* ``/`` truncates toward zero, ``MOD`` has the dividend's sign; both fail on 0.
* ``NOT`` and the shifts work at the width of their operand's type; ``SHR`` of a signed
  type shifts in copies of the sign (the register holds it sign-extended).
* **REAL** is IEEE single (numpy.float32 arithmetic), **LREAL** double; an operand is
  converted to the operation's real type first (an integer to the nearest REAL); an
  untyped real literal takes the other operand's real type, LREAL beside an integer;
  a real stored in an integer is rounded half away from zero (0 when not finite).
* ``FOR`` runs start, start + step, ... while not past the end (exact values: a loop
  always ends), the end evaluated before each pass and the step after it, as TwinCAT
  does; the control variable holds the current value narrowed, and after a
  loop that ran out the first value past the end, narrowed (for a subrange control
  variable only when that value is in the subrange; else it keeps its last value).
* ``a ** b`` is ``EXPT(a, b)``: binds tighter than ``*`` and less than unary ``-`` and
  ``NOT``, left to right; computed as an IEEE double power of the two values as they
  are (unnarrowed), the result a REAL (rounded once) when ``a`` is a REAL, else LREAL.
* Partial access ``v.%Xn .%Bn .%Wn .%Dn .%Ln``: part ``n`` of 1, 8, 16, 32, 64 bits
  of ``v``'s two's complement bit pattern (``.%B0`` the low byte), a BOOL or a BYTE,
  WORD, DWORD, LWORD; a write replaces those bits of ``v`` and keeps the others.
* ``AND(a, b, ...)``, ``OR``, ``XOR``, ``MOD(a, b)``, ``NOT(a)``: the operator applied
  from left to right.
* A **subrange** variable (``INT(-20..50)``) is its base type for every operation; a
  value stored in it (assignment, bit or part write, FB output, FOR value) is first
  narrowed to the base type, and one outside the bounds is a run-time error (IEC
  61131-3). Its initial value, when none is given, is the lower bound.
* A ``VAR_INPUT`` is assigned in the body like any variable (TwinCAT allows it).
* An **array** ``ARRAY[lo..hi] OF T`` holds ``hi - lo + 1`` values of ``T``; ``a[i]``
  with ``i`` outside ``lo..hi`` (the index's exact value) is a run-time error, a read
  as a write. A store in an element narrows as a store in a variable of ``T``. The
  initial list ``[1, 2(7), -3]`` fills the elements from the first (``n(v)`` is ``n``
  times ``v``); the elements left out start at ``T``'s initial value.
* **Enumerations** (``TYPE E : (A, B := 5, C) UINT; END_TYPE``): a member without a
  value is the previous one plus 1, from 0; a value is its base type's (INT when none
  is written) wherever it is used, compared, computed or stored (TwinCAT converts
  implicitly; an integer stored in an enumeration is narrowed to the base type); a
  variable starts at the first member. ``CASE`` compares the selector with ``E.B``.
* **Structs** are dicts, **arrays of any dimension** nested lists (see
  :mod:`tests.st_reference.composites` for their initial values); an assignment of a
  whole struct or array copies it (the two stay independent). SIZEOF lays structs out
  as TwinCAT 3 on x64 does (pack mode 8).
* **TIME and the calendar types**: see :mod:`tests.st_reference.time_values`.
* A **VAR_GLOBAL** is a variable like the block's own (one block uses it), which a
  FUNCTION of the program also writes (:class:`GlobalCall`).
"""

from __future__ import annotations

import copy
import math
from fractions import Fraction
from typing import Any

import numpy as np

from tests.st_reference.composites import InitTree, flat_items, parse_init, split_dims
from tests.st_reference.program import (
    ANY_INT,
    ANY_REAL,
    INT_TYPES,
    Access,
    Assign,
    AssignAccess,
    AssignBit,
    AssignIndex,
    AssignPart,
    Binary,
    BitRead,
    Call,
    Case,
    EnumLit,
    Exit,
    Expr,
    FbCall,
    For,
    GlobalCall,
    If,
    Index,
    Lit,
    PartRead,
    Program,
    RefAssign,
    Repeat,
    Stmt,
    Unary,
    Var,
    While,
)
from tests.st_reference.time_values import (
    TIME_BITS,
    TIME_TYPES,
    checked,
    time_binary,
    time_conversion,
    time_literal,
    time_prefix,
)

Value = Any  # int, bool, np.float32 (REAL), float (LREAL)


class StError(Exception):
    """The program fails at run time (a division by zero)."""


class TooLong(Exception):
    """The program runs more loop iterations than the evaluation allows."""


def is_int(t: str) -> bool:
    """An integer type or an untyped integer literal."""
    return t in INT_TYPES or t == ANY_INT


def is_real(t: str) -> bool:
    """REAL, LREAL or an untyped real literal."""
    return t in ("REAL", "LREAL", ANY_REAL)


def narrow(value: int, t: str) -> int:
    """``value`` as a ``t``: its low bits, two's complement for a signed ``t``."""
    if t == ANY_INT:
        return value
    bits, signed = INT_TYPES[t]
    value %= 1 << bits
    if signed and value >= 1 << (bits - 1):
        value -= 1 << bits
    return value


def register(value: int, t: str) -> int:
    """``value`` wrapped to the 64-bit register an intermediate of type ``t`` uses."""
    unsigned = t in INT_TYPES and INT_TYPES[t] == (64, False)
    return narrow(value, "ULINT" if unsigned else "LINT")


def int_result_type(a: str, b: str) -> str:
    """Static type of a binary integer operation."""
    if a == ANY_INT:
        return b
    if b == ANY_INT:
        return a
    (wa, sa), (wb, sb) = INT_TYPES[a], INT_TYPES[b]
    if wa != wb:
        return a if wa > wb else b
    if sa == sb:
        return a
    # Signed and unsigned of one width: the next wider signed type holds both.
    return {8: "INT", 16: "DINT", 32: "LINT"}.get(wa, "ULINT")


def nearest_real(x: int | Fraction) -> np.float32:
    """The float32 nearest to the exact number ``x`` (ties to an even significand),
    chosen among the neighbours of a first guess by comparing exact fractions: no
    conversion rounds twice here. (Only used below 2**64: no overflow.)"""
    exact = Fraction(x)
    with np.errstate(all="ignore"):
        guess = np.float32(float(exact))
    candidates = [np.nextafter(guess, np.float32(-np.inf)), guess,
                  np.nextafter(guess, np.float32(np.inf))]
    best = min(candidates, key=lambda c: (abs(Fraction(float(c)) - exact),
                                          int(np.float32(c).view(np.uint32)) & 1))
    return np.float32(best)


def literal(text: str) -> tuple[Value, str]:
    """Value and type of an ST literal, read from its text (IEC 61131-3 6.3.3):
    ``[TYPE#][sign]digits``, ``[TYPE#]base#digits`` with ``_`` separators, reals,
    ``TRUE``/``FALSE``. Untyped integers are ANY_INT, untyped reals ANY_REAL (a double)."""
    if text.upper() in ("TRUE", "FALSE"):
        return text.upper() == "TRUE", "BOOL"
    if text.startswith("'"):
        return string_literal(text), "STRING"
    t = ""
    body = text
    head, sep, rest = text.partition("#")
    if sep and (tt := time_prefix(head)) is not None:
        return time_literal(tt, rest), tt
    if sep and not head.isdigit():
        t, body = head.upper(), rest
    body = body.replace("_", "")
    if "." in body or ("E" in body.upper() and "#" not in body):
        if t == "REAL":
            return nearest_real(Fraction(body)), "REAL"
        return float(body), t or ANY_REAL
    base, sep, digits = body.partition("#")
    value = int(digits, int(base)) if sep else int(body, 10)
    return value, t or ANY_INT


_ESCAPES = {"$": "$", "'": "'", "L": "\n", "N": "\n", "P": "\f", "R": "\r", "T": "\t"}


def string_literal(text: str) -> str:
    """The characters of ``'...'`` (IEC 61131-3 table 6: ``$$ $' $L $N $P $R $T $hh``)."""
    body, out, i = text[1:-1], [], 0
    while i < len(body):
        if body[i] == "$":
            nxt = body[i + 1]
            if nxt.upper() in _ESCAPES:
                out.append(_ESCAPES[nxt.upper()])
                i += 2
            else:
                out.append(chr(int(body[i + 1:i + 3], 16)))
                i += 3
        else:
            out.append(body[i])
            i += 1
    return "".join(out)


def string_length(t: str) -> int | None:
    """The declared length of ``STRING[n]`` (80 for ``STRING``); None for other types."""
    if t == "STRING":
        return 80
    if t.startswith("STRING["):
        return int(t[7:-1])
    return None


def split_subrange(t: str) -> tuple[str, tuple[int, int] | None]:
    """``INT(-20..50)`` -> ``("INT", (-20, 50))``; any other type -> ``(t, None)``."""
    base, paren, rest = t.partition("(")
    if not paren:
        return t, None
    lo, _, hi = rest.rstrip(")").partition("..")
    return base, (int(lo), int(hi))


def split_array(t: str) -> tuple[int, int, str] | None:
    """``(lo, hi, element type)`` of ``ARRAY[lo..hi] OF T``; None for any other type."""
    if not t.startswith("ARRAY["):
        return None
    bounds, _, elem = t[len("ARRAY["):].partition("] OF ")
    if "," in bounds:
        return None
    lo, _, hi = bounds.partition("..")
    return int(lo), int(hi), elem


def real_to_int(x: float, t: str) -> int:
    """A real stored in an integer type: rounded half away from zero, narrowed."""
    if not math.isfinite(float(x)):
        return 0
    exact = Fraction(float(x))
    whole = math.floor(abs(exact))
    if abs(exact) - whole >= Fraction(1, 2):
        whole += 1
    return narrow(whole if exact >= 0 else -whole, t)


def to_type(value: Value, src: str, dst: str) -> Value:
    """``value`` of static type ``src`` stored as / passed as / converted to ``dst``."""
    length = string_length(dst)
    if length is not None:
        return str(value)[:length]  # a STRING[n] holds at most n characters
    if src in TIME_TYPES and dst in TIME_TYPES:
        return time_conversion(int(value), src, dst)
    if src in TIME_TYPES:  # to an integer: the count, narrowed
        return narrow(int(value), dst)
    if dst in TIME_TYPES:  # from an integer: the count (see time_values: Undefined)
        return checked(int(value), dst)
    if dst == "BOOL":
        return bool(value) if src == "BOOL" else value != 0
    if is_int(dst):
        if is_int(src):
            return narrow(int(value), dst)
        if src == "BOOL":
            return int(value)
        return real_to_int(value, dst)
    if dst == "REAL":
        if is_int(src) or src == "BOOL":
            return nearest_real(int(value))
        return np.float32(value)  # a double to single: numpy rounds to nearest
    if dst in ("LREAL", ANY_REAL):
        if is_int(src) or src == "BOOL":
            return float(int(value))  # Python rounds an int to the nearest double
        return float(value)
    raise TypeError(f"no conversion {src} -> {dst}")


class Evaluator:
    """Runs one :class:`Program` on its variables."""

    def __init__(self, program: Program, budget: int = 5000) -> None:
        #: Enumerations: each member's value, and the base type that holds them (INT
        #: when none is written). A value of an enumeration is its base type's.
        self.enum_values: dict[tuple[str, str], int] = {}
        self.enum_base: dict[str, str] = {}
        self.enum_first: dict[str, int] = {}
        for enum in program.enums:
            self.enum_base[enum.name] = enum.base or "INT"
            value = -1
            for member, given in enum.members:
                value = value + 1 if given is None else given
                self.enum_values[enum.name, member] = value
            self.enum_first[enum.name] = self.enum_values[enum.name, enum.members[0][0]]
        self.structs = {s.name: s.fields for s in program.structs}
        declared = program.types()
        #: ``REFERENCE TO T`` variables: the variable each refers to (None: unbound).
        self.refs: dict[str, str | None] = {
            n: None for n, t in declared.items() if t.startswith("REFERENCE TO ")}
        self.types = {n: self.resolve(split_subrange(t.removeprefix("REFERENCE TO "))[0])
                      for n, t in declared.items()}
        self.declared = declared
        self.bounds = {n: b for n, t in declared.items()
                       if (b := split_subrange(t)[1]) is not None}
        self.values: dict[str, Value] = {}
        self.budget = budget
        self.fb_inputs: dict[str, Value] = {"i": 0, "b": False}  # fb0's state
        self.arrays: dict[str, tuple[int, int, str]] = {}
        self.fb_acc = 0  # the VAR_INST n of fb0's METHOD Acc
        for name, _, init in program.variables:
            t = self.types[name]
            if t == "FB_Pass" or name in self.refs:
                continue
            array = split_array(t)
            if array is not None:
                self.arrays[name] = array
            if name in self.bounds and init is None:  # a subrange starts at its low bound
                self.values[name] = self.bounds[name][0]
            elif name in self.bounds:
                self.put(name, to_type(*literal(init.text), t))
            else:
                self.values[name] = self.initial(
                    declared[name], None if init is None else parse_init(init.text))
        self.body = program.body

    def resolve(self, t: str) -> str:
        """``t`` as it computes: an enumeration is its base type."""
        return self.enum_base.get(t, t)

    def initial(self, t: str, init: InitTree | None) -> Value:
        """The initial value of a ``t`` (IEC's: 0, 0.0, FALSE, '', an enumeration's first
        member, T#0s, a struct's declared field values, ...) with ``init`` applied."""
        dims = split_dims(t)
        if dims is not None:
            shape, elem = dims
            given = flat_items(init) if isinstance(init, list) else []
            if len(given) > math.prod(hi - lo + 1 for lo, hi in shape):
                raise ValueError(f"internal: {t} initial list too long")
            flat = [self.initial(elem, given[i] if i < len(given) else None)
                    for i in range(math.prod(hi - lo + 1 for lo, hi in shape))]

            def nest(items: list[Value], sizes: list[int]) -> list[Value]:
                if len(sizes) == 1:
                    return items
                step = len(items) // sizes[0]
                return [nest(items[k * step:(k + 1) * step], sizes[1:])
                        for k in range(sizes[0])]

            return nest(flat, [hi - lo + 1 for lo, hi in shape])
        if t in self.structs:
            given_fields = init if isinstance(init, dict) else {}
            return {f: self.initial(ft, given_fields[f] if f in given_fields else
                                    None if fi is None else parse_init(fi.text))
                    for f, ft, fi in self.structs[t]}
        if isinstance(init, str):
            return to_type(*self.literal(init), self.resolve(t))
        if t in self.enum_first:
            return self.enum_first[t]
        if t == "BOOL":
            return False
        if string_length(t) is not None:
            return ""
        if t in TIME_TYPES:
            return 0
        return to_type(0, ANY_INT, t)

    def literal(self, text: str) -> tuple[Value, str]:
        """Value and type of a literal or of an enumeration's ``E.Member``."""
        enum, dot, member = text.partition(".")
        if dot and (enum, member) in self.enum_values:
            return self.enum_values[enum, member], self.enum_base[enum]
        return literal(text)

    def _element(self, name: str, index: Expr) -> int:
        """The position in the array ``name`` of ``name[index]``."""
        lo, hi, _ = self.arrays[name]
        i = self.eval(index)
        assert isinstance(i, int)
        if not lo <= i <= hi:
            raise StError(f"{name}[{i}]: outside {lo}..{hi}")
        return i - lo

    def run(self) -> dict[str, Value]:
        """The variables after the body ran once."""
        self.block(self.body)
        return self.values

    # -- types --------------------------------------------------------------------

    def type_of(self, e: Expr) -> str:
        """Static type of ``e``."""
        if isinstance(e, Lit):
            return literal(e.text)[1]
        if isinstance(e, Var):
            return self.types[e.name]
        if isinstance(e, Index):
            return self.resolve(self.arrays[e.var][2])
        if isinstance(e, EnumLit):
            return self.enum_base[e.enum]
        if isinstance(e, Access):
            return self.resolve(self._path_type(e.var, e.steps))
        if isinstance(e, BitRead):
            return "BOOL"
        if isinstance(e, PartRead):
            return PART_TYPES[e.width]
        if isinstance(e, Unary):
            return self.type_of(e.operand)
        if isinstance(e, Binary):
            if e.op in ("=", "<>", "<", ">", "<=", ">="):
                return "BOOL"
            if e.op == "**":
                return "REAL" if self.type_of(e.left) == "REAL" else "LREAL"
            ta, tb = self.type_of(e.left), self.type_of(e.right)
            if ta in TIME_TYPES:  # TOD - TOD, DATE - DATE, DT - DT: a TIME
                return "TIME" if ta == tb and ta in ("TOD", "DATE", "DT") else ta
            return self._common(ta, tb)
        return self._call_type(e)

    def _path_type(self, var: str, steps: tuple[Any, ...]) -> str:
        """The declared type of ``var`` followed along fields and full subscripts."""
        t = self.declared[var]
        for step in steps:
            if isinstance(step, str):
                t = next(ft for f, ft, _ in self.structs[t] if f == step)
            else:
                dims = split_dims(t)
                assert dims is not None and len(dims[0]) == len(step)
                t = dims[1]
        return t

    def _locate(self, var: str, steps: tuple[Any, ...]) -> tuple[Any, Any]:
        """The container (a dict or list) and key of ``var`` followed along ``steps``;
        an index outside its bounds is a run-time error."""
        holder: Any = self.values
        key: Any = self.referred(var)
        t = self.declared[var]
        for step in steps:
            holder = holder[key]
            if isinstance(step, str):
                key = step
                t = next(ft for f, ft, _ in self.structs[t] if f == step)
                continue
            dims = split_dims(t)
            assert dims is not None
            for k, ((lo, hi), index) in enumerate(zip(dims[0], step, strict=True)):
                i = self.eval(index)
                if not lo <= i <= hi:
                    raise StError(f"{var}: index {i} outside {lo}..{hi}")
                if k > 0:
                    holder = holder[key]
                key = i - lo
            t = dims[1]
        return holder, key

    def _common(self, a: str, b: str) -> str:
        if a == b and a in TIME_TYPES:
            return a
        if a == "BOOL" and b == "BOOL":
            return "BOOL"
        if string_length(a) is not None:
            return "STRING"
        if is_int(a) and is_int(b):
            return int_result_type(a, b)
        if "LREAL" in (a, b):
            return "LREAL"
        if "REAL" in (a, b):
            return "REAL"
        if (a in INT_TYPES) or (b in INT_TYPES):
            return "LREAL"  # an untyped real literal and a typed integer: the default real
        return ANY_REAL

    def _call_type(self, e: Call) -> str:
        name = e.name
        if name == "SIZEOF":  # Beckhoff: the smallest unsigned type of the size
            n = self._sizeof(e)
            return "USINT" if n < 256 else "UINT" if n < 65536 else "UDINT"
        if name in STRING_FUNCTIONS:
            return STRING_FUNCTIONS[name]
        if name in OPERATOR_FUNCTIONS or name == "NOT":
            return self.type_of(operator_tree(e))
        if "TO_" in name:
            return name.split("TO_")[-1]
        if name in ("SHL", "SHR", "ROL", "ROR"):
            return self.type_of(e.args[0])
        if name.startswith("F_"):
            return name[2:]
        inputs = {"SEL": e.args[1:], "MUX": e.args[1:]}.get(name, e.args)
        t = self.type_of(inputs[0])
        for a in inputs[1:]:
            t = self._common(t, self.type_of(a))
        return t

    # -- expressions --------------------------------------------------------------------

    def eval(self, e: Expr) -> Value:
        """The value of ``e`` (an integer unnarrowed: a 64-bit intermediate)."""
        if isinstance(e, Lit):
            return literal(e.text)[0]
        if isinstance(e, Var):
            return self.values[self.referred(e.name)]
        if isinstance(e, EnumLit):
            return self.enum_values[e.enum, e.member]
        if isinstance(e, Access):
            holder, key = self._locate(e.var, e.steps)
            return holder[key]
        if isinstance(e, Index):
            array = self.values[e.var]
            assert isinstance(array, list)
            return array[self._element(e.var, e.index)]
        if isinstance(e, BitRead):
            t = self.types[e.var]
            pattern = self.values[e.var] % (1 << INT_TYPES[t][0])
            return (pattern >> e.bit) & 1 == 1
        if isinstance(e, PartRead):
            part = self._bits(e.var) >> (e.index * e.width) & ((1 << e.width) - 1)
            return part == 1 if e.width == 1 else part
        if isinstance(e, Unary):
            return self._unary(e)
        if isinstance(e, Binary):
            return self._binary(e)
        return self._call(e)

    def _unary(self, e: Unary) -> Value:
        t = self.type_of(e.operand)
        v = self.eval(e.operand)
        if e.op == "NOT":
            if t == "BOOL":
                return not v
            v = narrow(v, t)
            if t == ANY_INT or INT_TYPES[t][1]:
                return -v - 1
            return (1 << INT_TYPES[t][0]) - 1 - v
        if is_int(t):
            return register(-v, t)
        return -v

    def _binary(self, e: Binary) -> Value:
        ta, tb = self.type_of(e.left), self.type_of(e.right)
        a, b = self.eval(e.left), self.eval(e.right)
        op = e.op
        if op == "**":
            return _power(a, b, "REAL" if ta == "REAL" else "LREAL")
        if string_length(ta) is not None:
            return _compare(op, a, b)  # character codes, lexicographic
        if ta in TIME_TYPES:
            if op in ("=", "<>", "<", ">", "<=", ">="):
                return _compare(op, a, b)  # the counts, one type on both sides
            try:
                return time_binary(op, ta, a, tb, b)[1]
            except ZeroDivisionError:
                raise StError("division by zero") from None
        if ta == "BOOL" and tb == "BOOL":
            return {"AND": a and b, "OR": a or b, "XOR": a != b, "=": a == b,
                    "<>": a != b}[op]
        if is_int(ta) and is_int(tb):
            if op in ("=", "<>", "<", ">", "<=", ">="):
                return _compare(op, a, b)
            t = int_result_type(ta, tb)
            if op in ("/", "MOD") and b == 0:
                raise StError("division by zero")
            x, y = int(a), int(b)
            exact = {
                "+": lambda: x + y, "-": lambda: x - y, "*": lambda: x * y,
                "/": lambda: _trunc_div(x, y), "MOD": lambda: x - y * _trunc_div(x, y),
                "AND": lambda: x & y, "OR": lambda: x | y, "XOR": lambda: x ^ y,
            }[op]()
            return register(exact, t)
        # Reals: both operands converted to the operation's real type first.
        rt = self._common(ta, tb)
        x, y = to_type(a, ta, rt), to_type(b, tb, rt)
        if op in ("=", "<>", "<", ">", "<=", ">="):
            return _compare(op, x, y)
        if op == "/" and y == 0:
            raise StError("division by zero")
        with np.errstate(all="ignore"):
            return {"+": lambda: x + y, "-": lambda: x - y, "*": lambda: x * y,
                    "/": lambda: x / y}[op]()

    def _sizeof(self, e: Call) -> int:
        """Bytes of the variable ``e.args[0]`` (TwinCAT 3, x64): the integer types their
        width, BOOL 1, REAL 4, LREAL 8, STRING[n] n + 1, an array its elements'."""
        arg = e.args[0]
        assert isinstance(arg, Var)

        return self._size(self.declared[arg.name].removeprefix("REFERENCE TO "))[0]

    def _size(self, t: str) -> tuple[int, int]:
        """Bytes and alignment of a ``t`` (TwinCAT 3 x64, pack mode 8): a struct's fields
        each at a multiple of its alignment (an elementary type's size up to 8, an
        array's element's, a struct's largest), its size a multiple of its own."""
        dims = split_dims(t)
        if dims is not None:
            n, align = self._size(dims[1])
            return math.prod(hi - lo + 1 for lo, hi in dims[0]) * n, align
        if t in self.structs:
            at, largest = 0, 1
            for _, ft, _ in self.structs[t]:
                n, align = self._size(ft)
                at = -(-at // align) * align + n
                largest = max(largest, align)
            return -(-at // largest) * largest, largest
        length = string_length(t)
        if length is not None:
            return length + 1, 1
        base = self.resolve(split_subrange(t)[0])
        if base in INT_TYPES:
            n = INT_TYPES[base][0] // 8
        elif base in TIME_BITS:
            n = TIME_BITS[base] // 8
        else:
            n = {"BOOL": 1, "REAL": 4, "LREAL": 8}[base]
        return n, min(n, 8)

    def _call(self, e: Call) -> Value:
        name = e.name
        if name == "SIZEOF":
            return self._sizeof(e)
        if name in STRING_FUNCTIONS:
            return _string_function(name, [
                self.eval(a) if string_length(self.type_of(a)) is not None else
                to_type(self.eval(a), self.type_of(a), "INT") for a in e.args])
        if name in OPERATOR_FUNCTIONS or name == "NOT":
            return self.eval(operator_tree(e))
        args = [self.eval(a) for a in e.args]  # a function evaluates all its inputs
        types = [self.type_of(a) for a in e.args]
        if "TO_" in name:
            src, dst = name.split("TO_")[0].rstrip("_"), name.split("TO_")[-1]
            v, t = args[0], types[0]
            if src and is_int(src) and is_int(t):
                v, t = narrow(v, src), src  # the function's input is a ``src``
            return to_type(v, t, dst)
        if name.startswith("F_"):  # the identity function of the prelude: a typed input
            return to_type(args[0], types[0], name[2:])
        if name in ("SHL", "SHR", "ROL", "ROR"):
            t = types[0]
            bits = INT_TYPES[t][0]
            v, n = narrow(args[0], t), args[1]
            if name == "SHL":
                return narrow(v << n, t)
            if name == "SHR":
                return v >> n  # Python's >> keeps the sign: the arithmetic shift
            n %= bits
            pattern = v % (1 << bits)
            rotated = (pattern << n | pattern >> (bits - n)) if name == "ROL" else (
                pattern >> n | pattern << (bits - n))
            return narrow(rotated, t)
        t = self._call_type(e)
        if name in ("SEL", "MUX"):
            k = int(args[0])
            inputs = [to_type(v, s, t) for v, s in zip(args[1:], types[1:], strict=True)]
            if not 0 <= k < len(inputs):
                raise StError("MUX selector out of range")
            return inputs[k]
        vals = [to_type(v, s, t) for v, s in zip(args, types, strict=True)]
        if name == "MIN":
            return min(vals)
        if name == "MAX":
            return max(vals)
        mn, x, mx = vals  # LIMIT(MN, IN, MX) = MAX(MN, MIN(IN, MX))
        return max(mn, min(x, mx))

    # -- statements ------------------------------------------------------------------

    def block(self, stmts: list[Stmt] | tuple[Stmt, ...]) -> None:
        """Run statements in order."""
        for s in stmts:
            self.statement(s)

    def _bits(self, name: str) -> int:
        """The bit pattern of an integer variable: its two's complement, non-negative."""
        return self.values[name] % (1 << INT_TYPES[self.types[name]][0])

    def referred(self, name: str) -> str:
        """The variable ``name`` is, or refers to (a REFERENCE TO); an unbound reference
        fails."""
        if name not in self.refs:
            return name
        target = self.refs[name]
        if target is None:
            raise StError(f"{name} refers to nothing")
        return target

    def store(self, name: str, value: Value, src: str) -> None:
        """Assignment: the value narrowed / converted to the variable's type."""
        name = self.referred(name)
        self.put(name, self.converted(value, src, self.types[name]))

    def converted(self, value: Value, src: str, dst: str) -> Value:
        """``value`` stored in a ``dst``: a struct or an array is copied whole."""
        if isinstance(value, (dict, list)):
            return copy.deepcopy(value)
        return to_type(value, src, self.resolve(dst))

    def put(self, name: str, value: Value) -> None:
        """Store a value of the variable's (base) type; outside its subrange it fails."""
        bounds = self.bounds.get(name)
        if bounds is not None and not bounds[0] <= value <= bounds[1]:
            raise StError(f"{name} := {value}: outside {bounds}")
        self.values[name] = value

    def statement(self, s: Stmt) -> None:
        """Run one statement."""
        if isinstance(s, Assign):
            self.store(s.var, self.eval(s.value), self.type_of(s.value))
        elif isinstance(s, GlobalCall):
            self._global_call(s)
        elif isinstance(s, AssignAccess):
            value = self.eval(s.value)  # TwinCAT: the value first, then the place
            holder, key = self._locate(s.var, s.steps)
            holder[key] = self.converted(value, self.type_of(s.value),
                                         self._path_type(s.var, s.steps))
        elif isinstance(s, RefAssign):
            self.refs[s.ref] = s.target
        elif isinstance(s, AssignBit):
            t = self.types[s.var]
            bits = INT_TYPES[t][0]
            pattern = self.values[s.var] % (1 << bits)
            if self.eval(s.value):
                pattern |= 1 << s.bit
            else:
                pattern &= ~(1 << s.bit)
            self.put(s.var, narrow(pattern, t))
        elif isinstance(s, AssignIndex):
            array = self.values[s.var]
            assert isinstance(array, list)
            value = self.converted(self.eval(s.value), self.type_of(s.value),
                                   self.arrays[s.var][2])
            array[self._element(s.var, s.index)] = value
        elif isinstance(s, AssignPart):
            # The value is stored in the part as in a variable of the part's type.
            part = to_type(self.eval(s.value), self.type_of(s.value), PART_TYPES[s.width])
            low = s.index * s.width
            keep = self._bits(s.var) & ~(((1 << s.width) - 1) << low)
            self.put(s.var, narrow(keep | int(part) << low, self.types[s.var]))
        elif isinstance(s, If):
            self.block(s.then if self.eval(s.cond) else s.orelse)
        elif isinstance(s, Exit):
            raise _ExitLoop
        elif isinstance(s, Case):
            self._case(s)
        elif isinstance(s, FbCall):
            self._fb_call(s)
        elif isinstance(s, While):
            while self.eval(s.cond):
                if not self._iteration(s.body):
                    break
        elif isinstance(s, Repeat):
            while self._iteration(s.body) and not self.eval(s.cond):
                pass
        else:
            self._for(s)

    def _global_call(self, s: GlobalCall) -> None:
        """The function's input narrowed to DINT; ``g := g + x`` in the register of
        their common type, narrowed to the global's; its result the global as a DINT."""
        x = to_type(self.eval(s.value), self.type_of(s.value), "DINT")
        t = self.types[s.glob]
        self.put(s.glob, narrow(register(self.values[s.glob] + x, int_result_type(
            t, "DINT")), t))
        if s.q_to is not None:
            self.store(s.q_to, to_type(self.values[s.glob], t, "DINT"), "DINT")

    def _fb_call(self, s: FbCall) -> None:
        """``FB_Pass``: inputs stored (narrowed to DINT), ``q := i; qb := b``, outputs
        stored in their targets (a bit target is a read-modify-write). Its METHOD
        ``Acc``: ``n := n + x``, the result ``n * 2`` (``t`` is 1 again at every call),
        each narrowed to DINT, stored in the target."""
        if s.method:
            x = to_type(self.eval(s.i), self.type_of(s.i), "DINT") if s.i is not None else 0
            self.fb_acc = narrow(self.fb_acc + int(x), "DINT")
            if s.q_to is not None:
                self.store(s.q_to, narrow(self.fb_acc * 2, "DINT"), "DINT")
            return
        if s.i is not None:
            self.fb_inputs["i"] = to_type(self.eval(s.i), self.type_of(s.i), "DINT")
        if s.b is not None:
            self.fb_inputs["b"] = bool(self.eval(s.b))
        if s.q_to is not None:
            self.store(s.q_to, self.fb_inputs["i"], "DINT")
        if s.qb_to is not None:
            self.statement(AssignBit(s.qb_to[0], s.qb_to[1], Lit(
                "TRUE" if self.fb_inputs["b"] else "FALSE")))

    def _iteration(self, body: tuple[Stmt, ...]) -> bool:
        """Run a loop body once; False after EXIT."""
        self.budget -= 1
        if self.budget < 0:
            raise TooLong
        try:
            self.block(body)
        except _ExitLoop:
            return False
        return True

    def _case(self, s: Case) -> None:
        """The first arm with a label equal to the selector (or a range holding it)."""
        v = self.eval(s.selector)
        for labels, body in s.arms:
            for label in labels:
                if isinstance(label, tuple):
                    hit = literal(label[0].text)[0] <= v <= literal(label[1].text)[0]
                else:
                    hit = v == self.eval(label)
                if hit:
                    self.block(body)
                    return
        self.block(s.orelse)

    def _for(self, s: For) -> None:
        self.store(s.var, self.eval(s.start), self.type_of(s.start))
        current = self.values[s.var]
        step = 1 if s.step is None else self.eval(s.step)
        while (step > 0 and current <= self.eval(s.end)) or (
                step < 0 and current >= self.eval(s.end)):
            self.budget -= 1
            if self.budget < 0:
                raise TooLong
            self.put(s.var, narrow(current, self.types[s.var]))
            try:
                self.block(s.body)
            except _ExitLoop:
                return
            # The end before each pass, the step after it, the variable as the body left it.
            step = 1 if s.step is None else self.eval(s.step)
            current = self.values[s.var] + step
        after = narrow(current, self.types[s.var])
        bounds = self.bounds.get(s.var)
        if bounds is None or bounds[0] <= after <= bounds[1]:
            self.values[s.var] = after


#: The string functions (IEC 61131-3 table 36) and their result types.
STRING_FUNCTIONS = {"LEN": "INT", "FIND": "INT", "FLEN5": "INT", "CONCAT": "STRING",
                    "LEFT": "STRING", "RIGHT": "STRING", "MID": "STRING", "INSERT": "STRING",
                    "DELETE": "STRING", "REPLACE": "STRING"}


def _string_function(name: str, a: list[Any]) -> Value:
    """Positions count from 1; L and P are INT (already narrowed)."""
    if name == "LEN":
        return len(a[0])
    if name == "FLEN5":  # the prelude's FUNCTION of a STRING[5] input
        return len(a[0][:5])
    if name == "CONCAT":
        return "".join(a)
    if name == "LEFT":
        return a[0][:max(a[1], 0)]
    if name == "RIGHT":
        return a[0][len(a[0]) - a[1]:] if 0 < a[1] <= len(a[0]) else (
            a[0] if a[1] > len(a[0]) else "")
    if name == "MID":  # MID(IN, L, P)
        s, n, p = a
        return s[p - 1:p - 1 + n] if p >= 1 and n > 0 else ""
    if name == "FIND":  # 0 when IN2 is not in IN1
        return a[0].find(a[1]) + 1
    if name == "INSERT":  # INSERT(IN1, IN2, P): IN2 after the P-th character
        s, t, p = a
        return s[:p] + t + s[p:]
    if name == "DELETE":  # DELETE(IN, L, P)
        s, n, p = a
        return s[:p - 1] + s[p - 1 + n:]
    s, t, n, p = a  # REPLACE(IN1, IN2, L, P)
    return s[:p - 1] + t + s[p - 1 + n:]


#: The operators as functions (IEC 61131-3 tables 28-31); ``NOT(a)`` is ``NOT a``.
OPERATOR_FUNCTIONS = {"ADD": "+", "MUL": "*", "SUB": "-", "DIV": "/", "GT": ">",
                      "GE": ">=", "EQ": "=", "LE": "<=", "LT": "<", "NE": "<>",
                      "AND": "AND", "OR": "OR", "XOR": "XOR", "MOD": "MOD"}
#: The type of a part of each width.
PART_TYPES = {1: "BOOL", 8: "BYTE", 16: "WORD", 32: "DWORD", 64: "LWORD"}


def _power(a: Value, b: Value, t: str) -> Value:
    """``a ** b``: the IEEE double power (numpy's, with IEEE's infinities and NaN),
    rounded to a REAL when ``t`` is REAL."""
    with np.errstate(all="ignore"):
        result = np.power(np.float64(float(a)), np.float64(float(b)))
    return np.float32(result) if t == "REAL" else float(result)


def operator_tree(e: Call) -> Expr:
    """``ADD(a, b, c)`` as ``(a + b) + c``; ``GT(a, b, c)`` as ``a > b AND b > c``."""
    if e.name == "NOT":
        return Unary("NOT", e.args[0])
    op = OPERATOR_FUNCTIONS[e.name]
    if op in ("+", "*", "-", "/", "AND", "OR", "XOR", "MOD"):
        tree = e.args[0]
        for a in e.args[1:]:
            tree = Binary(op, tree, a)
        return tree
    pairs = [Binary(op, a, b) for a, b in zip(e.args, e.args[1:], strict=False)]
    tree = pairs[0]
    for p in pairs[1:]:
        tree = Binary("AND", tree, p)
    return tree


class _ExitLoop(Exception):
    """EXIT: leaves the innermost loop."""


def _trunc_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def _compare(op: str, a: Value, b: Value) -> bool:
    return bool({"=": a == b, "<>": a != b, "<": a < b, ">": a > b, "<=": a <= b,
                 ">=": a >= b}[op])


def run(program: Program, budget: int = 5000) -> dict[str, Value]:
    """The variables of ``program`` after one run.

    Raises
    ------
    StError
        When the program fails (division by zero, MUX selector out of range).
    TooLong
        When its loops run more than ``budget`` iterations together.
    Undefined
        When a TIME leaves what TwinCAT and the project's documented rule agree on.
    """
    return Evaluator(program, budget).run()
