"""The differential test's draws of TIME, LTIME and the calendar types, enumerations,
structs, multi-dimensional arrays and global variables (mixed into
:class:`tests.st_reference.generator.ProgramBuilder`).

Names of types and globals carry the program's tag: the programs of a batch are one
library, where types and ``VAR_GLOBAL`` are shared.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from tests.st_reference.program import (
    INT_TYPES,
    Access,
    Assign,
    AssignAccess,
    Binary,
    Call,
    Case,
    EnumLit,
    EnumType,
    Expr,
    Lit,
    Stmt,
    StructType,
    Var,
)

_INTS = tuple(INT_TYPES)
TIME_KINDS = ("TIME", "LTIME", "TOD", "DT", "DATE")


@dataclass(frozen=True)
class Place:
    """A scalar the program can read and write: ``var`` followed by ``steps`` (field
    names, or the bounds of an array's subscript, filled with indices when drawn)."""

    var: str
    steps: tuple[str | tuple[tuple[int, int], ...], ...]
    type: str  # an elementary type, or an enumeration's name


def time_literal(r: random.Random, t: str) -> Lit:
    """A literal of a time or calendar type, in its short or long prefix."""
    if t in ("TIME", "LTIME"):
        units = ["d", "h", "m", "s", "ms"] + (["us", "ns"] if t == "LTIME" else [])
        limits = {"d": 3 if t == "LTIME" else 20, "h": 23, "m": 59, "s": 59, "ms": 999,
                  "us": 999, "ns": 999}
        # IEC 61131-3's duration: units from the largest written down to the smallest,
        # none left out between (T#1d2h, not T#1d2m).
        last = len(units) - 1 if t == "TIME" or r.random() < 0.4 else 4
        first = r.randint(0, last)
        chosen = units[first:r.randint(first, last) + 1]
        body = "".join(f"{r.randint(0, limits[u])}{u}" for u in chosen)
        prefix = r.choice(["T#", "TIME#"]) if t == "TIME" else r.choice(["LTIME#", "LT#"])
        return Lit(prefix + body)
    clock = f"{r.randint(0, 23)}:{r.randint(0, 59)}:{r.randint(0, 59)}"
    date = f"{r.randint(1990, 2090)}-{r.randint(1, 12):02d}-{r.randint(1, 28):02d}"
    if t == "TOD":
        frac = f".{r.randint(0, 999)}" if r.random() < 0.4 else ""
        return Lit(f"{r.choice(['TOD#', 'TIME_OF_DAY#'])}{clock}{frac}")
    if t == "DATE":
        return Lit(f"{r.choice(['D#', 'DATE#'])}{date}")
    return Lit(f"{r.choice(['DT#', 'DATE_AND_TIME#'])}{date}-{clock}")


class CompositeDraws:
    """Declarations and expressions of the newer types; the builder provides the
    integer and BOOL expressions they nest."""

    r: random.Random
    tag: str

    def int_expr(self, depth: int) -> Expr:
        """An integer expression (the builder's)."""
        raise NotImplementedError

    def bool_expr(self, depth: int) -> Expr:
        """A BOOL expression (the builder's)."""
        raise NotImplementedError

    def real_or_int(self, depth: int) -> Expr:
        """A real or integer expression (the builder's)."""
        raise NotImplementedError

    def statements(self, depth: int, in_loop: bool) -> list[Stmt]:
        """Statements (the builder's)."""
        raise NotImplementedError

    def not_constant(self, e: Expr) -> Expr:
        """``e``, made to name a variable when it names none (the builder's)."""
        raise NotImplementedError

    # -- declarations ---------------------------------------------------------------

    def draw_composites(self, int_scalars: list[tuple[str, str]]
                        ) -> list[tuple[str, str, Lit | None]]:
        """The enumerations, structs, arrays, time variables and globals of a program:
        sets ``enums``, ``structs``, ``places``, ``times``, ``enum_vars``,
        ``struct_vars``, ``global_names``; returns the variables to declare."""
        r, tag = self.r, self.tag
        self.enums: list[EnumType] = []
        for k in range(r.randint(0, 2)):
            members: list[tuple[str, int | None]] = []
            value = -1
            for m in "ABCD"[:r.randint(2, 4)]:
                if r.random() < 0.4:
                    value += 1 + r.randint(0, 5)
                    members.append((m, value))
                else:
                    value += 1
                    members.append((m, None))
            base = r.choice([None, None, "INT", "DINT", "UINT", "USINT", "BYTE", "WORD",
                             "SINT", "LINT"])
            self.enums.append(EnumType(f"E{k}_{tag}", tuple(members), base))
        self.times = [(f"t{k}", t) for k, t in enumerate(
            ["TIME", "TIME", r.choice(["LTIME", "TIME"]), *r.sample(TIME_KINDS[1:], 2)])]
        variables: list[tuple[str, str, Lit | None]] = [
            (n, t, time_literal(r, t) if r.random() < 0.6 else None) for n, t in self.times]
        self.enum_vars: list[tuple[str, str]] = []
        for k in range(3 if self.enums else 0):
            e = r.choice(self.enums)
            self.enum_vars.append((f"e{k}", e.name))
            variables.append((f"e{k}", e.name, self.enum_value(e.name)
                              if r.random() < 0.5 else None))
        self.structs: list[StructType] = []
        self.places: list[Place] = [Place(n, (), t) for n, t in self.times + self.enum_vars]
        self.struct_vars: list[tuple[str, str]] = []
        if r.random() < 0.7:
            self._draw_structs(variables)
        self.arrays_md: list[tuple[str, str]] = []
        for k in range(r.randint(1, 2)):
            dims = tuple((lo, lo + r.randint(0, 3)) for lo in
                         (r.randint(-2, 2) for _ in range(r.choice([2, 2, 3]))))
            elem = r.choice([*_INTS, "BOOL", "LREAL", "TIME",
                             *(e.name for e in self.enums)])
            size = 1
            for lo, hi in dims:
                size *= hi - lo + 1
            bounds = ",".join(f"{lo}..{hi}" for lo, hi in dims)
            if k == 1 and r.random() < 0.3:  # the type of the first: one copies the other
                dims, md_type = self.places[-1].steps[0], self.arrays_md[0][1]
                elem = md_type.partition(" OF ")[2]
                size = 1
                for lo, hi in dims:
                    size *= hi - lo + 1
            else:
                md_type = f"ARRAY[{bounds}] OF {elem}"
            self.arrays_md.append((f"m{k}", md_type))
            variables.append((f"m{k}", md_type,
                              self.list_init(elem, size) if r.random() < 0.6 else None))
            self.places.append(Place(f"m{k}", (dims,), elem))
        # Globals: an integer (among the integers the builder uses) and one of the above.
        self.global_names = {f"g0_{tag}"}
        if r.random() < 0.7:
            name, t, init = r.choice(variables)
            variables.remove((name, t, init))
            g_name = f"g1_{tag}"
            variables.append((g_name, t, init))
            self.global_names.add(g_name)
            self._rename(name, g_name)
        g_int = r.choice(_INTS)
        int_scalars.append((f"g0_{tag}", g_int))
        variables.append((f"g0_{tag}", g_int, None if r.random() < 0.5 else Lit("7")))
        return variables

    def _rename(self, old: str, new: str) -> None:
        self.places = [Place(new if p.var == old else p.var, p.steps, p.type)
                       for p in self.places]
        self.times = [(new if n == old else n, t) for n, t in self.times]
        self.enum_vars = [(new if n == old else n, t) for n, t in self.enum_vars]
        self.struct_vars = [(new if n == old else n, t) for n, t in self.struct_vars]
        self.arrays_md = [(new if n == old else n, t) for n, t in self.arrays_md]

    def _draw_structs(self, variables: list[tuple[str, str, Lit | None]]) -> None:
        r, tag = self.r, self.tag
        inner_fields: list[tuple[str, str, Lit | None]] = []
        kinds = [*r.sample(_INTS, 2), "BOOL", "TIME", *(e.name for e in self.enums[:1])]
        for k, t in enumerate(kinds):
            inner_fields.append((f"f{k}", t, self.scalar_literal(t)
                                 if r.random() < 0.4 else None))
        inner = StructType(f"S0_{tag}", tuple(inner_fields))
        lo = r.randint(-1, 1)
        arr_t = r.choice(_INTS)
        outer = StructType(f"S1_{tag}", (
            ("x", r.choice(_INTS), None), ("s", inner.name, None),
            ("a", f"ARRAY[{lo}..{lo + 2}] OF {arr_t}",
             self.list_init(arr_t, 3) if r.random() < 0.4 else None)))
        self.structs = [inner, outer]
        for n in ("st0", "st1"):
            variables.append((n, outer.name, Lit(self.struct_init(outer))
                              if r.random() < 0.5 else None))
            self.struct_vars.append((n, outer.name))
            self.places.append(Place(n, ("x",), outer.fields[0][1]))
            self.places.append(Place(n, ("a", ((lo, lo + 2),)), arr_t))
            self.places += [Place(n, ("s", f), t) for f, t, _ in inner.fields]
        alo = r.randint(0, 1)
        dims = ((alo, alo + r.randint(0, 2)),)
        variables.append(("sa0", f"ARRAY[{alo}..{dims[0][1]}] OF {inner.name}",
                          Lit("[" + ",".join(self.struct_init(inner) for _ in
                                             range(r.randint(1, dims[0][1] - alo + 1)))
                              + "]")
                          if r.random() < 0.3 else None))
        self.places += [Place("sa0", (dims, f), t) for f, t, _ in inner.fields]

    def struct_init(self, s: StructType) -> str:
        """``(f := v, s := (g := w))`` naming some of ``s``'s fields."""
        r = self.r
        parts = []
        for f, t, _ in s.fields:
            if r.random() < 0.5:
                continue
            inner = next((x for x in self.structs if x.name == t), None)
            if inner is not None:
                parts.append(f"{f}:=" + self.struct_init(inner))
            elif t.startswith("ARRAY"):
                parts.append(f"{f}:=" + self.list_init(t.partition(" OF ")[2], 3).text)
            else:
                parts.append(f"{f}:={self.scalar_literal(t).text}")
        return "(" + ",".join(parts or [f"{s.fields[0][0]}:="
                                        f"{self.scalar_literal(s.fields[0][1]).text}"]) + ")"

    def list_init(self, elem: str, size: int) -> Lit:
        """``[v, n(v), ...]`` of at most ``size`` values."""
        r = self.r
        items, left = [], r.randint(1, size)
        while left > 0:
            count = r.randint(1, left) if r.random() < 0.3 else 1
            value = self.scalar_literal(elem).text
            items.append(f"{count}({value})" if count > 1 else value)
            left -= count
        return Lit("[" + ",".join(items) + "]")

    def scalar_literal(self, t: str) -> Lit:
        """A literal of an elementary type or an enumeration."""
        r = self.r
        if t in TIME_KINDS:
            return time_literal(r, t)
        if t == "BOOL":
            return Lit(r.choice(["TRUE", "FALSE"]))
        if t == "LREAL":
            return Lit(f"{r.randint(-999, 999) / 8}")
        if t in INT_TYPES:
            bits, signed = INT_TYPES[t]
            lo = -(1 << (bits - 1)) if signed else 0
            hi = (1 << (bits - 1)) - 1 if signed else (1 << bits) - 1
            return Lit(str(r.choice([r.randint(max(lo, -9), min(hi, 20)), lo, hi])))
        return Lit(self.enum_value(t).text)

    def enum_value(self, enum: str) -> Lit:
        """One of the members of ``enum``, as a literal ``E.M``."""
        e = next(x for x in self.enums if x.name == enum)
        return Lit(f"{enum}.{self.r.choice(e.members)[0]}")

    # -- expressions -----------------------------------------------------------------

    def place(self, kinds: tuple[str, ...], depth: int) -> Expr | None:
        """A read of one of the places of a type in ``kinds`` (None when none is)."""
        chosen = [p for p in self.places if p.type in kinds]
        if not chosen:
            return None
        p = self.pick(chosen)
        return Access(p.var, self._steps(p, depth)) if p.steps else Var(p.var)

    def pick(self, places: list[Place]) -> Place:
        """A variable first, then one of its places (a struct has many: its variables
        would else crowd out the others)."""
        var = self.r.choice(sorted({p.var for p in places}))
        return self.r.choice([p for p in places if p.var == var])

    def _steps(self, p: Place, depth: int) -> tuple[str | tuple[Expr, ...], ...]:
        """The place's steps with indices: mostly constants inside the bounds, some
        clamped with LIMIT, a few any integer (outside: a run-time error)."""
        r = self.r
        out: list[str | tuple[Expr, ...]] = []
        for step in p.steps:
            if isinstance(step, str):
                out.append(step)
                continue
            indices: list[Expr] = []
            for lo, hi in step:
                kind = r.randint(0, 19)
                if kind < 14:
                    indices.append(Lit(str(r.randint(lo, hi))))
                elif kind < 19:
                    indices.append(Call("LIMIT", (Lit(str(lo)), self.int_expr(depth),
                                                  Lit(str(hi)))))
                else:  # not a constant: a constant outside is a compile error
                    indices.append(self.not_constant(self.int_expr(depth)))
            out.append(tuple(indices))
        return tuple(out)

    def enum_typed(self, e: Expr) -> bool:
        """Whether ``e`` is of an enumeration type (the reference sees its base type)."""
        if isinstance(e, EnumLit):
            return True
        if isinstance(e, Var):
            return e.name in dict(self.enum_vars)
        if isinstance(e, Access):
            names = [s for s in e.steps if isinstance(s, str)]
            return any(p.var == e.var and len(p.steps) == len(e.steps) and p.type in {
                x.name for x in self.enums} and [s for s in p.steps if isinstance(s, str)]
                == names for p in self.places)
        return isinstance(e, Call) and e.name == "SEL" and self.enum_typed(e.args[1])

    def enum_expr(self, enum: str, depth: int) -> Expr:
        """A value of ``enum``: a member, a variable or field, ``SEL`` of two."""
        r = self.r
        kind = r.randint(0, 5)
        if kind <= 1:
            e = next(x for x in self.enums if x.name == enum)
            return EnumLit(enum, r.choice(e.members)[0])
        if kind == 5 and depth > 0:
            return Call("SEL", (self.bool_expr(depth - 1), self.enum_expr(enum, depth - 1),
                                self.enum_expr(enum, depth - 1)))
        return self.place((enum,), depth) or EnumLit(enum, "A")

    def time_expr(self, t: str, depth: int) -> Expr:
        """An expression of the time or calendar type ``t`` (mostly staying where
        TwinCAT and the project agree: a difference of the larger and the smaller)."""
        r = self.r
        if depth <= 0 or r.randint(0, 9) < 3:
            return (self.place((t,), depth) if r.random() < 0.6 else None) or time_literal(
                r, t)
        kind = r.randint(0, 7)
        if t in ("TIME", "LTIME"):
            a, b = self.time_expr(t, depth - 1), self.time_expr(t, depth - 1)
            if kind <= 1:
                return Binary("+", a, b)
            if kind == 2:
                return Binary("-", Call("MAX", (a, b)), Call("MIN", (a, b)))
            if kind == 3:
                n: Expr = Lit(str(r.randint(0, 9)))
                if r.random() < 0.3:
                    n = Call("LIMIT", (Lit("0"), self.int_expr(depth - 1), Lit("9")))
                return Binary("*", a, n)
            if kind == 4:
                return Binary("/", a, Lit(str(r.choice([1, 2, 4, 5, 10]))))
            if kind == 5:
                return Call(r.choice(["MAX", "MIN"]), (a, b)) if r.random() < 0.5 else Call(
                    "SEL", (self.bool_expr(depth - 1), a, b))
            if kind == 6:
                other = "LTIME" if t == "TIME" else "TIME"
                return Call(f"{other}_TO_{t}", (self.time_expr(other, depth - 1),))
            if t == "TIME" and r.random() < 0.5:
                src = r.choice(["TOD", "DT", "DATE"])
                x, y = self.time_expr(src, depth - 1), self.time_expr(src, depth - 1)
                return Binary("-", Call("MAX", (x, y)), Call("MIN", (x, y)))
            return Call(f"UDINT_TO_{t}", (Call("LIMIT", (
                Lit("0"), self.int_expr(depth - 1), Lit("100000"))),))
        if kind <= 2 and t in ("TOD", "DT"):
            return Binary(r.choice("+-"), self.time_expr(t, depth - 1),
                          self.time_expr("TIME", depth - 1))
        if kind <= 4 and t in ("TOD", "DATE"):
            return Call(f"DT_TO_{t}", (self.time_expr("DT", depth - 1),))
        if kind == 5:
            return Call(r.choice(["MAX", "MIN"]), (self.time_expr(t, depth - 1),
                                                   self.time_expr(t, depth - 1)))
        return self.time_expr(t, 0)

    def composite_int(self, depth: int) -> Expr:
        """An integer from the newer types: a field or element, an enumeration's value,
        a TIME's count."""
        r = self.r
        kind = r.randint(0, 3)
        if kind == 0 and self.times:
            _, t = r.choice(self.times)
            return Call(f"{t}_TO_{r.choice(_INTS)}", (self.time_expr(t, depth - 1),))
        if kind == 1 and self.enum_vars:
            return self.enum_expr(r.choice(self.enum_vars)[1], depth - 1)
        return self.place(_INTS, depth - 1) or self.int_expr(depth - 1)

    def composite_bool(self, depth: int) -> Expr:
        """A comparison of two times or two enumeration values, or a BOOL place."""
        r = self.r
        kind = r.randint(0, 2)
        ops = ("=", "<>", "<", ">", "<=", ">=")
        if kind == 0 and self.times:
            _, t = r.choice(self.times)
            return Binary(r.choice(ops), self.time_expr(t, depth - 1),
                          self.time_expr(t, depth - 1))
        if kind == 1 and self.enum_vars:
            _, e = r.choice(self.enum_vars)
            return Binary(r.choice(ops), self.enum_expr(e, depth - 1),
                          self.enum_expr(e, depth - 1))
        return self.place(("BOOL",), depth - 1) or self.bool_expr(depth - 1)

    # -- statements ------------------------------------------------------------------

    def composite_statement(self, depth: int, in_loop: bool) -> list[Stmt]:
        """A store in a time, enumeration, field or element; a copy of a whole struct
        (or of its inner struct or array field, or into an element of the array of
        structs) or of a whole multi-dimensional array; a CASE over an enumeration."""
        r = self.r
        kind = r.randint(0, 6)
        if kind == 0 and self.struct_vars:
            a, b = r.sample(self.struct_vars, 2)
            if r.random() < 0.4:
                return [Assign(a[0], Var(b[0]))]
            if r.random() < 0.3:  # an array field, whole
                return [AssignAccess(a[0], ("a",), Access(b[0], ("a",)))]
            source = Access(b[0], ("s",))
            if r.random() < 0.5 and any(p.var == "sa0" for p in self.places):
                sa = next(p for p in self.places if p.var == "sa0")
                index = self._steps(Place("sa0", sa.steps[:1], ""), depth)
                return [AssignAccess("sa0", index, source)]
            return [AssignAccess(a[0], ("s",), source)]
        md = self.arrays_md
        if kind == 6 and len(md) == 2 and md[0][1] == md[1][1]:
            return [Assign(md[0][0], Var(md[1][0]))]  # a whole array copied
        if kind == 1 and self.enum_vars and depth > 0:
            selector_var, e = r.choice(self.enum_vars)
            members = [m for m, _ in next(x for x in self.enums if x.name == e).members]
            r.shuffle(members)
            arms = []
            while members and len(arms) < 3:
                take = members[:r.randint(1, 2)]
                members = members[len(take):]
                arms.append((tuple(EnumLit(e, m) for m in take),
                             tuple(self.statements(depth - 1, in_loop))))
            orelse = tuple(self.statements(depth - 1, in_loop)) if r.random() < 0.5 else ()
            selector = self.place((e,), 1) or Var(selector_var)
            return [Case(selector, tuple(arms), orelse)]
        if not self.places:
            return []
        p = self.pick(self.places)
        if p.type in TIME_KINDS:
            value = self.time_expr(p.type, r.randint(0, 3))
        elif p.type == "BOOL":
            value = self.bool_expr(r.randint(0, 3))
        elif p.type == "LREAL":
            value = self.real_or_int(r.randint(0, 3))
        elif p.type in INT_TYPES:
            value = self.int_expr(r.randint(0, 3))
        elif r.random() < 0.1:  # TwinCAT stores an integer in an enumeration (not strict)
            value = Lit(str(r.randint(0, 9)))
        else:
            value = self.enum_expr(p.type, r.randint(0, 2))
        if p.steps:
            return [AssignAccess(p.var, self._steps(p, r.randint(0, 2)), value)]
        return [Assign(p.var, value)]
