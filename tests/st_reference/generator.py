"""Random well-typed ST programs of the differential test.

Programs mix every integer width (SINT..ULINT, BYTE..LWORD), BOOL, REAL and LREAL;
expressions nest operators (``**`` included, with and without redundant parentheses),
literals in every base and typed form, shifts, rotations, conversions, the selection
functions, the operators as functions (``AND(a, b, c)``, ``MOD(a, b)``, ``NOT(a)``) and
partial access (``v.%B1``); statements assign, write bits and parts, branch and loop
with any step, negative ones over unsigned counters included. Some variables are
subranges (stores mostly inside their bounds, some outside: a run-time error) and some
are ``VAR_INPUT``s the body assigns. TIME, LTIME and the calendar types,
enumerations, structs, multi-dimensional arrays and globals are drawn by
:mod:`tests.st_reference.generator_composites`. Only what the README claims is
generated.

A program is built from a seed with :class:`random.Random` (uniform choices at every
level, so programs are as deep as asked); hypothesis draws the seeds (:func:`programs`,
reproducible with ``derandomize``), the campaign counts them.
"""

from __future__ import annotations

import random
import re

from hypothesis import strategies as st

from tests.st_reference.generator_composites import CompositeDraws
from tests.st_reference.program import (
    ANY_INT,
    INT_TYPES,
    Assign,
    AssignBit,
    AssignIndex,
    AssignPart,
    Binary,
    BitRead,
    Call,
    Case,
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
    expr_text,
    names_used,
    program_text,
)
from tests.st_reference.semantics import Evaluator

INT_NAMES = tuple(INT_TYPES)
_ARITH = ("+", "-", "*", "/", "MOD", "AND", "OR", "XOR")
_COMPARE = ("=", "<>", "<", ">", "<=", ">=")
_SHIFTS = ("SHL", "SHR", "ROL", "ROR")
_LOGIC = ("AND", "OR", "XOR")



def _range(t: str) -> tuple[int, int]:
    bits, signed = INT_TYPES[t]
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)


def _digits(value: int, base: int, r: random.Random) -> str:
    text = {2: f"{value:b}", 8: f"{value:o}", 16: f"{value:X}", 10: str(value)}[base]
    if len(text) > 3 and _flag(r):
        cut = r.randint(1, len(text) - 1)
        text = f"{text[:cut]}_{text[cut:]}"  # IEC allows single underscores between digits
    return text if base == 10 else f"{base}#{text}"


def _value(r: random.Random, lo: int, hi: int) -> int:
    """Mostly small values, some at and near the limits."""
    kind = r.randint(0, 5)
    if kind <= 2:
        return r.randint(max(lo, -10), min(hi, 10))
    if kind == 3:
        return r.choice([lo, hi, lo + 1, hi - 1, 0])
    return r.randint(lo, hi)


def int_literal(r: random.Random, t: str | None = None) -> Lit:
    """An integer literal: untyped (ANY_INT) or ``T#``, decimal or based."""
    typed = t if t is not None else r.choice([None, None, *INT_NAMES])
    lo, hi = _range(typed) if typed else (0, (1 << 63) - 1)
    value = _value(r, lo, hi)
    base = 10 if value < 0 else r.choice([10, 10, 16, 8, 2])
    text = _digits(abs(value), base, r)
    if value < 0:
        text = "-" + text
    return Lit(f"{typed}#{text}" if typed else text)


def string_literal(r: random.Random, nonempty: bool = False) -> Lit:
    """A ``'...'`` literal of 0..15 characters, some written as ``$`` escapes."""
    parts = []
    for _ in range(r.randint(1 if nonempty else 0, 15)):
        parts.append(r.choice(["a", "b", "c", "X", "0", " ", "$$", "$'", "$N", "$41", "z"]))
    return Lit("'" + "".join(parts) + "'")


def real_literal(r: random.Random) -> Lit:
    """A real literal, untyped or ``REAL#`` / ``LREAL#``, in decimal or exponent form."""
    mantissa = r.randint(-99999, 99999)
    scale = r.randint(-3, 3)
    exp = r.choice(["", "", "E3", "E-2", "E+18", "E10"])
    digits = str(abs(mantissa)).rjust(4, "0")
    text = f"{digits[:-3]}.{digits[-3:]}{exp}" if scale >= 0 else f"{abs(mantissa)}.0{exp}"
    if mantissa < 0:
        text = "-" + text
    prefix = r.choice(["", "REAL#", "LREAL#"])
    return Lit(prefix + text)


class ProgramBuilder(CompositeDraws):
    """Draws one program: its variables first, then statements over them. ``tag``
    makes the names of its types and globals its own in a batch."""

    def __init__(self, r: random.Random, tag: str = "x") -> None:
        self.r = r
        self.tag = tag
        count = r.randint(2, 6)
        self.ints = [(f"v{k}", r.choice(INT_NAMES)) for k in range(count)]
        self.loops = [(f"i{k}", r.choice(INT_NAMES)) for k in range(2)]
        self.step_var = ("k0", r.choice(["SINT", "INT", "DINT", "LINT"]))
        self.subs = [(f"u{k}", *_subrange(r)) for k in range(r.randint(0, 2))]
        self.bools = ["b0", "b1"]
        self.reals = [("r0", "REAL"), ("l0", "LREAL")]
        variables: list[tuple[str, str, Lit | None]] = []
        for n, t in [*self.ints, *self.loops, self.step_var]:
            variables.append((n, t, int_literal(r, t) if _flag(r) else None))
        for n, base, (lo, hi) in self.subs:
            init = Lit(str(r.randint(lo, hi))) if _flag(r) else None
            variables.append((n, f"{base}({lo}..{hi})", init))
        for n in self.bools:
            variables.append((n, "BOOL", Lit(r.choice(["TRUE", "FALSE"]))))
        for n, t in self.reals:
            variables.append((n, t, real_literal(r) if _flag(r) else None))
        self.arrays: list[tuple[str, str, int, int]] = []
        for k in range(r.randint(0, 2)):
            lo = r.randint(-3, 2)
            elem = r.choice([*INT_NAMES, "REAL", "LREAL", "BOOL"])
            self.arrays.append((f"a{k}", elem, lo, lo + r.randint(0, 5)))
        for n, elem, lo, hi in self.arrays:
            variables.append((n, f"ARRAY[{lo}..{hi}] OF {elem}",
                              self.array_init(elem, hi - lo + 1) if _flag(r) else None))
        self.strings = [("s0", f"STRING[{r.randint(1, 12)}]"), ("s1", "STRING")]
        for n, t in self.strings:
            variables.append((n, t, string_literal(r) if _flag(r) else None))
        # A reference to one of the integer variables of a type (REF= picks which).
        ref_type = r.choice(self.ints)[1]
        self.ref = ("rf0", ref_type)
        self.ref_targets = [n for n, t in self.ints if t == ref_type]
        variables.append(("rf0", f"REFERENCE TO {ref_type}", None))
        # Some integer variables are inputs, which the body may assign (as TwinCAT allows).
        inputs = {n for n, _ in self.ints if r.random() < 0.3}
        variables += self.draw_composites(self.ints)  # after the inputs: globals are not
        self.program = Program(variables, [], inputs, self.global_names, self.enums,
                               self.structs)
        self.counter = ("n0", "INT")  # bounds WHILE and REPEAT: compiled code must end
        variables.append((*self.counter, None))
        variables.append(("fb0", "FB_Pass", None))
        self.typer = Evaluator(self.program)  # after the last variable: SIZEOF names any
        self.protected: set[str] = {self.step_var[0], self.counter[0]}

    def type_of(self, e: Expr) -> str:
        """Static type (the reference's rules)."""
        return self.typer.type_of(e)

    def array_init(self, elem: str, length: int) -> Lit:
        """An initial list of at most ``length`` values of ``elem``, some repeated
        (``2(7)``)."""
        r = self.r
        items: list[str] = []
        left = r.randint(1, length)
        while left > 0:
            if elem == "BOOL":
                value = r.choice(["TRUE", "FALSE"])
            elif elem in ("REAL", "LREAL"):
                value = real_literal(r).text
            else:
                value = int_literal(r, elem).text if _flag(r) else str(
                    _value(r, *_range(elem)))
            count = r.randint(1, left) if r.random() < 0.3 else 1
            items.append(f"{count}({value})" if count > 1 else value)
            left -= count
        return Lit("[" + ",".join(items) + "]")

    def element(self, kinds: tuple[str, ...], depth: int) -> Index | None:
        """An element of an array whose element type is one of ``kinds`` (None when the
        program has none): mostly at an index inside the bounds, a constant or one
        clamped by ``LIMIT``; at times any integer (outside them, a run-time error)."""
        r = self.r
        arrays = [a for a in self.arrays if a[1] in kinds]
        if not arrays:
            return None
        n, _, lo, hi = r.choice(arrays)
        kind = r.randint(0, 9)
        index: Expr
        if kind <= 3:
            index = Lit(str(r.randint(lo, hi)))
        elif kind <= 7:
            index = Call("LIMIT", (Lit(f"DINT#{lo}"), self.int_expr(depth),
                                   Lit(f"DINT#{hi}")))
        elif kind == 8:
            index = Var(r.choice([v for v, _ in self.ints + self.loops]))
        else:
            index = self.not_constant(self.int_expr(depth))
        return Index(n, index)

    # -- expressions ------------------------------------------------------------------

    def int_expr(self, depth: int) -> Expr:
        """An integer expression."""
        r = self.r
        names = [n for n, _ in self.ints + self.loops] + [n for n, _, _ in self.subs]
        if r.random() < 0.1 and (el := self.element(INT_NAMES, depth - 1)) is not None:
            return el
        if depth > 0 and r.random() < 0.08:
            return self.composite_int(depth)
        if depth <= 0 or r.randint(0, 9) < 3:
            if r.random() < 0.05:
                return Var(self.ref[0])
            return Var(r.choice(names)) if _flag(r) else int_literal(r)
        kind = r.randint(0, 13)
        if kind <= 4:
            return Binary(r.choice(_ARITH), self.int_expr(depth - 1),
                          self.int_expr(depth - 1), paren=_flag(r))
        if kind == 12:
            return self.part_read(r.choice([8, 16, 32, 64]))
        if kind == 13:
            fn = r.choice([*_LOGIC, "MOD", "NOT"])
            count = 1 if fn == "NOT" else 2 if fn == "MOD" else r.randint(2, 3)
            return Call(fn, tuple(self.int_expr(depth - 1) for _ in range(count)))
        if kind == 5:
            return Unary(r.choice(["-", "NOT"]), self.int_expr(depth - 1),
                         paren=_flag(r))
        if kind == 6:
            a = self.typed_int(depth - 1)
            bits = INT_TYPES[self.type_of(a)][0]
            n = int_literal(r, r.choice(["USINT", "UINT"]))
            if _flag(r):
                n = Lit(str(r.randint(0, bits + 2)))
            return Call(r.choice(_SHIFTS), (a, n))
        if kind == 7:
            e = self.int_expr(depth - 1)
            t = self.type_of(e)
            src = r.choice(["", t if t != ANY_INT else "", *INT_NAMES])
            return Call(f"{src}_TO_{r.choice(INT_NAMES)}" if src else
                        f"TO_{r.choice(INT_NAMES)}", (e,))
        if kind == 8:
            fn = r.choice(["MIN", "MAX", "LIMIT", "ADD", "MUL", "SUB", "DIV"])
            count = 3 if fn == "LIMIT" else 2 if fn in ("SUB", "DIV") else r.randint(2, 3)
            return Call(fn, tuple(self.int_expr(depth - 1) for _ in range(count)))
        if kind == 9:
            if _flag(r):
                return Call("SEL", (self.bool_expr(depth - 1), self.int_expr(depth - 1),
                                    self.int_expr(depth - 1)))
            count = r.randint(2, 3)
            return Call("MUX", (Lit(str(r.randint(0, count - 1))),
                                *(self.int_expr(depth - 1) for _ in range(count))))
        if kind == 10 and _flag(r):
            return Call(f"F_{r.choice(INT_NAMES)}", (self.int_expr(depth - 1),))
        if kind == 10 and _flag(r):
            fn = r.choice(["LEN", "FLEN5", "FIND"])
            args: tuple[Expr, ...] = (self.string_expr(depth - 1),)
            if fn == "FIND":
                args += (string_literal(r, nonempty=True),)
            return Call(fn, args)
        if kind == 11 and r.random() < 0.3:
            every = [n for n, _, _ in self.program.variables if n != "fb0"]
            return Call("SIZEOF", (Var(r.choice(every)),))
        if kind == 10:
            real = self.real_expr(depth - 1)
            return Call(f"{self.type_of(real).replace('ANY_REAL', 'LREAL')}_TO_"
                        f"{r.choice(INT_NAMES)}", (real,))
        return Var(r.choice(names))

    def part_read(self, width: int) -> Expr:
        """``v.%Xn`` (a BOOL) or a part of ``width`` bits of an integer variable wide
        enough (any other variable when none is)."""
        r = self.r
        wide = [(n, t) for n, t in self.ints + self.loops if INT_TYPES[t][0] >= width]
        if not wide:
            return Var(r.choice([n for n, _ in self.ints]))
        n, t = r.choice(wide)
        return PartRead(n, width, r.randint(0, INT_TYPES[t][0] // width - 1))

    def typed_int(self, depth: int) -> Expr:
        """An integer expression of a concrete type, not an enumeration (a shift's input:
        ANY_BIT)."""
        e = self.int_expr(depth)
        if self.type_of(e) == ANY_INT or self.enum_typed(e):
            e = Call(f"TO_{self.r.choice(INT_NAMES)}", (e,))
        return e

    def bool_expr(self, depth: int) -> Expr:
        """A BOOL expression."""
        r = self.r
        if r.random() < 0.1 and (el := self.element(("BOOL",), depth - 1)) is not None:
            return el
        if depth > 0 and r.random() < 0.1:
            return self.composite_bool(depth)
        if depth <= 0 or r.randint(0, 9) < 2:
            kind = r.randint(0, 3)
            if kind == 0:
                return Var(r.choice(self.bools))
            if kind == 1:
                n, t = r.choice(self.ints)
                return BitRead(n, r.randint(0, INT_TYPES[t][0] - 1))
            if kind == 2:
                return self.part_read(1)
            return Lit(r.choice(["TRUE", "FALSE"]))
        kind = r.randint(0, 7)
        if kind == 7:
            fn = r.choice([*_LOGIC, "NOT"])
            count = 1 if fn == "NOT" else r.randint(2, 3)
            return Call(fn, tuple(self.bool_expr(depth - 1) for _ in range(count)))
        if kind <= 1:
            return Binary(r.choice(_COMPARE), self.int_expr(depth - 1),
                          self.int_expr(depth - 1), paren=_flag(r))
        if kind == 2:
            names = [n for n, _ in self.ints]
            middle = tuple(Var(r.choice(names)) for _ in range(r.randint(0, 1)))
            return Call(r.choice(["GT", "GE", "EQ", "LE", "LT", "NE"]) if not middle else
                        r.choice(["GT", "GE", "EQ", "LE", "LT"]),
                        (self.int_expr(depth - 1), *middle, self.int_expr(depth - 1)))
        if kind == 3:
            return Binary(r.choice(_COMPARE), self.real_expr(depth - 1),
                          self.real_or_int(depth - 1), paren=_flag(r))
        if kind == 4 and _flag(r):
            return Binary(r.choice(_COMPARE), self.string_expr(depth - 1),
                          self.string_expr(depth - 1), paren=_flag(r))
        if kind == 4:
            return Unary("NOT", self.bool_expr(depth - 1), paren=_flag(r))
        return Binary(r.choice(["AND", "OR", "XOR", "=", "<>"]),
                      self.bool_expr(depth - 1), self.bool_expr(depth - 1),
                      paren=_flag(r))

    def string_expr(self, depth: int) -> Expr:
        """A STRING expression (positions and lengths where the standard defines them)."""
        r = self.r
        if depth <= 0 or r.randint(0, 9) < 4:
            if _flag(r):
                return Var(r.choice([n for n, _ in self.strings]))
            return string_literal(r)
        fn = r.choice(["CONCAT", "LEFT", "RIGHT", "MID", "INSERT", "DELETE", "REPLACE"])
        a = self.string_expr(depth - 1)

        def n() -> Lit:
            return Lit(str(r.randint(0, 9)))

        def p() -> Lit:
            return Lit(str(r.randint(1, 9)))

        if fn == "CONCAT":
            return Call(fn, (a, *(self.string_expr(depth - 1) for _ in range(r.randint(1, 2)))))
        if fn in ("LEFT", "RIGHT"):
            return Call(fn, (a, n()))
        if fn in ("MID", "DELETE"):
            return Call(fn, (a, n(), p()))
        if fn == "INSERT":
            return Call(fn, (a, self.string_expr(depth - 1), n()))
        return Call(fn, (a, self.string_expr(depth - 1), n(), p()))

    def real_or_int(self, depth: int) -> Expr:
        """A real or an integer expression (an operand of a real operation)."""
        return self.real_expr(depth) if _flag(self.r) else self.int_expr(depth)

    def real_expr(self, depth: int) -> Expr:
        """A REAL or LREAL expression."""
        r = self.r
        if r.random() < 0.1 and (el := self.element(("REAL", "LREAL"), depth - 1)):
            return el
        if depth <= 0 or r.randint(0, 9) < 3:
            if _flag(r):
                return Var(r.choice([n for n, _ in self.reals]))
            return real_literal(r)
        kind = r.randint(0, 5)
        if kind == 5:
            base = self.real_expr(depth - 1) if r.randint(0, 3) else self.int_expr(depth - 1)
            return Binary("**", base, self.real_or_int(depth - 1), paren=_flag(r))
        if kind <= 1:
            left = self.real_expr(depth - 1)
            right = self.real_or_int(depth - 1)
            if _flag(r):
                left, right = right, left
            return Binary(r.choice(["+", "-", "*", "/"]), left, right,
                          paren=_flag(r))
        if kind == 2:
            return Unary("-", self.real_expr(depth - 1), paren=_flag(r))
        if kind == 3:
            e = self.typed_int(depth - 1)
            return Call(f"{self.type_of(e)}_TO_{r.choice(['REAL', 'LREAL'])}",
                        (e,))
        e = self.real_expr(depth - 1)
        src = self.type_of(e).replace("ANY_REAL", "LREAL")
        return Call(f"{src}_TO_{'LREAL' if src == 'REAL' else 'REAL'}", (e,))

    # -- statements --------------------------------------------------------------------

    def statements(self, depth: int, in_loop: bool) -> list[Stmt]:
        """One to four statements."""
        out: list[Stmt] = []
        for _ in range(self.r.randint(1, 4 if depth > 1 else 2)):
            out.extend(self.statement(depth, in_loop))
        return out

    def statement(self, depth: int, in_loop: bool) -> list[Stmt]:
        """A statement (two when a loop's variable step is set first)."""
        r = self.r
        kind = r.randint(0, 13)
        if r.random() < 0.06:  # through the reference: rebind it, or store into it
            if _flag(r):
                return [RefAssign(self.ref[0], r.choice(self.ref_targets))]
            return [Assign(self.ref[0], self.int_expr(r.randint(0, 3)))]
        free = [(n, t) for n, t in self.ints + self.loops if n not in self.protected]
        edepth = r.randint(0, 4)
        if r.random() < 0.25 and (composite := self.composite_statement(depth, in_loop)):
            return composite
        if r.random() < 0.04:  # the global through the program's FUNCTION
            glob = f"g0_{self.tag}"
            target = r.choice(free)[0] if free and _flag(r) else None
            return [GlobalCall(f"FG_{self.tag}", glob, self.int_expr(edepth), target)]
        if kind <= 3 and free:
            n, _ = r.choice(free)
            value = self.int_expr(edepth) if r.randint(0, 5) else self.real_expr(edepth)
            return [Assign(n, value)]
        if kind == 4:
            n, t = r.choice(self.reals)
            return [Assign(n, self.real_or_int(edepth))]
        if kind == 5 and _flag(r):
            return [Assign(r.choice([n for n, _ in self.strings]), self.string_expr(edepth))]
        if kind == 5:
            return [Assign(r.choice(self.bools), self.bool_expr(edepth))]
        if kind == 6 and free and _flag(r):
            n, t = r.choice(free)
            return [AssignBit(n, r.randint(0, INT_TYPES[t][0] - 1),
                              self.bool_expr(edepth))]
        if kind == 6 and free:
            n, t = r.choice(free)
            width = r.choice([w for w in (1, 8, 16, 32, 64) if w <= INT_TYPES[t][0]])
            value = self.bool_expr(edepth) if width == 1 else self.int_expr(edepth)
            return [AssignPart(n, width, r.randint(0, INT_TYPES[t][0] // width - 1), value)]
        if kind == 7 and depth > 0:
            return [If(self.bool_expr(edepth), tuple(self.statements(depth - 1, in_loop)),
                       tuple(self.statements(depth - 1, in_loop))
                       if _flag(r) else ())]
        if kind == 8 and in_loop:
            return [If(self.bool_expr(edepth), (Exit(),))]
        if kind == 10 and depth > 0:
            return [self.case(depth, in_loop)]
        if kind in (11, 12) and depth > 0 and not in_loop:
            return self.bounded_loop(depth, kind == 11)
        if kind == 9 and (store := self.subrange_store(edepth)) is not None:
            return [store]
        if kind == 9 and self.arrays:
            return [self.element_store(edepth)]
        if kind == 13 and free:
            q, _ = r.choice(free)
            w, wt = r.choice(free)
            return [FbCall(self.int_expr(edepth) if r.random() < 0.8 else None,
                           self.bool_expr(edepth) if r.random() < 0.8 else None,
                           q if _flag(r) else None,
                           (w, r.randint(0, INT_TYPES[wt][0] - 1)) if _flag(r) else None,
                           method=_flag(r))]
        loop = self.loop(depth) if depth > 0 else []
        return loop or [Assign(r.choice(self.bools), self.bool_expr(edepth))]

    def element_store(self, depth: int) -> Stmt:
        """``a[i] := e;`` with a value of the element's kind."""
        r = self.r
        _, elem, _, _ = r.choice(self.arrays)
        target = self.element((elem,), depth)
        assert target is not None
        if elem == "BOOL":
            value = self.bool_expr(depth)
        elif elem in ("REAL", "LREAL"):
            value = self.real_or_int(depth)
        else:
            value = self.int_expr(depth) if r.randint(0, 5) else self.real_expr(depth)
        return AssignIndex(target.var, target.index, value)  # an array of that kind

    def subrange_store(self, depth: int) -> Stmt | None:
        """A store in a subrange variable: mostly a value inside it, at times any value
        (outside it, the program fails at run time) or a bit."""
        r = self.r
        subs = [v for v in self.subs if v[0] not in self.protected]
        if not subs:
            return None
        n, _, (lo, hi) = r.choice(subs)
        kind = r.randint(0, 7)
        if kind == 0:  # any value; not a constant (the compiler refuses one outside)
            return Assign(n, self.not_constant(self.int_expr(depth)))
        if kind == 1:
            return AssignBit(n, r.randint(0, 3), self.bool_expr(depth))
        e = self.int_expr(depth)
        if lo < 0 <= hi:  # e MOD k lies in [-(k - 1), k - 1]
            return Assign(n, Binary("MOD", e, Lit(str(min(-lo, hi) + 1))))
        width = Lit(str(hi - lo + 1))  # lo + ((e MOD w) + w) MOD w lies in [lo, hi]
        inside = Binary("MOD", Binary("+", Binary("MOD", e, width), width), width)
        return Assign(n, Binary("+", Lit(str(lo)), inside))

    def not_constant(self, e: Expr) -> Expr:
        """``e``, or ``e + 0 * v`` when it names no variable (``SIZEOF(v)`` is a constant):
        a store of a constant outside a subrange is a compile error, of any other value a
        run-time one."""
        if names_used([Assign("_", e)]) - {"_"} and "SIZEOF(" not in expr_text(e):
            return e
        return Binary("+", e, Binary("*", Lit("0"), Var(self.ints[0][0])))

    def case(self, depth: int, in_loop: bool) -> Case:
        """A CASE over an integer expression, labels and ranges near its values."""
        r = self.r
        arms = []
        for _ in range(r.randint(1, 3)):
            labels: list[Lit | tuple[Lit, Lit]] = []
            for _ in range(r.randint(1, 2)):
                lo = r.randint(-3, 6)
                labels.append(Lit(str(lo)) if lo < 0 or _flag(r) else (
                    Lit(str(lo)), Lit(str(lo + r.randint(0, 4)))))
            arms.append((tuple(labels), tuple(self.statements(depth - 1, in_loop))))
        orelse = tuple(self.statements(depth - 1, in_loop)) if _flag(r) else ()
        return Case(self.int_expr(r.randint(0, 2)), tuple(arms), orelse)

    def bounded_loop(self, depth: int, while_loop: bool) -> list[Stmt]:
        """A WHILE or REPEAT whose condition also counts ``n0`` up to a bound, so that
        the compiled code ends even where it would disagree with the reference."""
        r = self.r
        n = self.counter[0]
        bound = Binary("<" if while_loop else ">=", Var(n), Lit(str(r.randint(1, 6))))
        cond = Binary("AND" if while_loop else "OR", self.bool_expr(r.randint(0, 2)), bound)
        body = (Assign(n, Binary("+", Var(n), Lit("1"))),
                *self.statements(depth - 1, True))
        init = Assign(n, Lit("0"))
        return [init, While(cond, body) if while_loop else Repeat(body, cond)]

    def loop(self, depth: int) -> list[Stmt]:
        """A FOR loop over a control variable no statement inside assigns."""
        r = self.r
        controls = [(n, t) for n, t in self.loops if n not in self.protected]
        if self.subs and r.random() < 0.2:
            controls = [(n, b) for n, b, _ in self.subs if n not in self.protected]
        if not controls:
            return []
        n, t = r.choice(controls)
        lo, hi = _range(t)
        bounds = next((b for v, _, b in self.subs if v == n), None)

        def bound() -> Expr:
            if r.randint(0, 4):
                return Lit(str(r.randint(max(lo, -8), min(hi, 12))) if _flag(
                    r) else str(r.randint(-8, 12)))
            return self.int_expr(2)  # any value: the evaluation budget bounds the loop

        start, end = bound(), bound()
        if bounds is not None:  # a start inside the subrange, or not a constant
            start = Lit(str(r.randint(*bounds))) if _flag(r) else self.not_constant(start)
        before: list[Stmt] = []
        step: Expr | None = None
        kind = r.randint(0, 3)
        if kind == 1:
            step = Lit(str(r.choice([1, 2, 3, -1, -2, -3])))
        elif kind == 2:
            step = Var(self.step_var[0])
            before.append(Assign(self.step_var[0],
                                 Lit(str(r.choice([1, 2, 5, -1, -2, -4])))))
        elif kind == 3:
            step = Binary("-", Lit("0"), Lit(str(r.randint(1, 3))))  # folded
        self.protected.add(n)
        body = tuple(self.statements(depth - 1, True))
        self.protected.discard(n)
        return [*before, For(n, start, end, step, body)]


def _subrange(r: random.Random) -> tuple[str, tuple[int, int]]:
    """A base type and bounds inside it, around 0 or above it."""
    base = r.choice(["SINT", "INT", "DINT", "USINT", "UINT", "LINT"])
    lo_t, hi_t = _range(base)
    lo = r.choice([max(lo_t, -r.randint(1, 40)), r.randint(0, 5)])
    lo = max(lo, lo_t)
    return base, (lo, min(hi_t, lo + r.randint(3, 60)))


def program_from_seed(seed: int) -> Program:
    """The random well-typed program of ``seed``."""
    r = random.Random(seed)
    builder = ProgramBuilder(r, _base36(seed % 36**5))
    program = builder.program
    program.body = builder.statements(r.randint(1, 3), False)
    if r.random() < 0.8:  # mostly bound before use (unbound: both sides must fail)
        program.body.insert(0, RefAssign(builder.ref[0], r.choice(builder.ref_targets)))
    used = names_used(program.body)  # fewer characters for blark to parse
    program.variables = [v for v in program.variables if v[0] in used]
    words = {w for _, t, init in program.variables
             for w in re.findall(r"\w+", t + " " + (init.text if init else ""))}
    for s in reversed(program.structs):  # an outer struct names the inner one
        if s.name in words:
            words |= {w for _, t, i in s.fields
                      for w in re.findall(r"\w+", t + " " + (i.text if i else ""))}
    program.structs = [s for s in program.structs if s.name in words]
    words |= _enum_names(program.body)
    fn = f"FG_{builder.tag}"
    if fn in used:
        program.global_functions = {fn: f"g0_{builder.tag}"}
    program.enums = [e for e in program.enums if e.name in words]
    return program


def _enum_names(body: list[Stmt]) -> set[str]:
    """The enumerations the body names (``E.M`` of one not otherwise declared)."""
    return {m.group(1) for m in re.finditer(r"(\w+)\.\w", program_text(Program([], body)))}


def _base36(n: int) -> str:
    digits = "0123456789abcdefghijklmnopqrstuvwxyz"
    out = ""
    while True:
        n, d = divmod(n, 36)
        out = digits[d] + out
        if n == 0:
            return out


def programs() -> st.SearchStrategy[Program]:
    """Hypothesis strategy of random well-typed programs."""
    return st.integers(0, 2**64 - 1).map(program_from_seed)


def _flag(r: random.Random) -> bool:
    return r.random() < 0.5
