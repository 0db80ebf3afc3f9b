"""Programs of the differential test as a small tree, and their ST text.

The tree is what the reference evaluates (:mod:`tests.st_reference.semantics`); the
text, printed with IEC 61131-3's operator precedence (parentheses only where the tree
needs them, plus the redundant ones a node asks for), is what the compiler gets. Nothing
here knows a value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Width and signedness of the integer types (IEC 61131-3, table 10).
INT_TYPES: dict[str, tuple[int, bool]] = {
    "SINT": (8, True), "INT": (16, True), "DINT": (32, True), "LINT": (64, True),
    "USINT": (8, False), "UINT": (16, False), "UDINT": (32, False), "ULINT": (64, False),
    "BYTE": (8, False), "WORD": (16, False), "DWORD": (32, False), "LWORD": (64, False),
}
REAL_TYPES = ("REAL", "LREAL")
#: The type of an untyped integer literal: it takes the other operand's type.
ANY_INT = "ANY_INT"
ANY_REAL = "ANY_REAL"


@dataclass(frozen=True)
class Lit:
    """A literal as written; the reference reads its value and type from the text."""

    text: str


@dataclass(frozen=True)
class Var:
    """A variable of the program."""

    name: str


@dataclass(frozen=True)
class Unary:
    """``-e`` or ``NOT e``."""

    op: str
    operand: Expr
    paren: bool = False


@dataclass(frozen=True)
class Binary:
    """``a op b`` for an IEC operator (``** + - * / MOD AND OR XOR = <> < > <= >=``)."""

    op: str
    left: Expr
    right: Expr
    paren: bool = False


@dataclass(frozen=True)
class Call:
    """A standard function: ``SHL SHR ROL ROR MIN MAX LIMIT SEL MUX``, an operator as a
    function (``ADD``, ``AND``, ``NOT``, ...) or a conversion ``S_TO_T`` / ``TO_T``
    (``name`` is the whole name)."""

    name: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class BitRead:
    """``v.n``."""

    var: str
    bit: int


#: Partial access: the size prefix of each width (IEC 61131-3 table 17).
PART_PREFIXES = {1: "X", 8: "B", 16: "W", 32: "D", 64: "L"}


@dataclass(frozen=True)
class PartRead:
    """``v.%Bn`` (``width`` 8), ``v.%Xn`` (1), ``%W`` (16), ``%D`` (32), ``%L`` (64)."""

    var: str
    width: int
    index: int


@dataclass(frozen=True)
class Index:
    """``a[i]``: an element of the one-dimensional array ``a``."""

    var: str
    index: Expr


@dataclass(frozen=True)
class EnumLit:
    """``E.Member``: a value of the enumeration ``E`` (qualified, as TwinCAT writes it)."""

    enum: str
    member: str


#: A step of an :class:`Access`: a field name, or the indices of one array subscript.
Step = str | tuple["Expr", ...]


@dataclass(frozen=True)
class Access:
    """``v.f[i, j].g``: fields of structs and elements of (multi-dimensional) arrays."""

    var: str
    steps: tuple[Step, ...]


Expr = Lit | Var | Unary | Binary | Call | BitRead | PartRead | Index | EnumLit | Access


@dataclass(frozen=True)
class Assign:
    """``v := e;``."""

    var: str
    value: Expr


@dataclass(frozen=True)
class AssignBit:
    """``v.n := e;``."""

    var: str
    bit: int
    value: Expr


@dataclass(frozen=True)
class AssignPart:
    """``v.%Bn := e;`` (and the other widths)."""

    var: str
    width: int
    index: int
    value: Expr


@dataclass(frozen=True)
class AssignIndex:
    """``a[i] := e;``."""

    var: str
    index: Expr
    value: Expr


@dataclass(frozen=True)
class AssignAccess:
    """``v.f[i, j].g := e;``."""

    var: str
    steps: tuple[Step, ...]
    value: Expr


@dataclass(frozen=True)
class If:
    """``IF c THEN ... ELSE ... END_IF``."""

    cond: Expr
    then: tuple[Stmt, ...]
    orelse: tuple[Stmt, ...] = ()


@dataclass(frozen=True)
class For:
    """``FOR v := start TO end BY step DO ... END_FOR`` (``step`` None: no ``BY``)."""

    var: str
    start: Expr
    end: Expr
    step: Expr | None
    body: tuple[Stmt, ...]


@dataclass(frozen=True)
class Exit:
    """``EXIT;`` (inside a loop)."""


@dataclass(frozen=True)
class Case:
    """``CASE sel OF 1, 3..5: ... ELSE ... END_CASE`` (labels: literals and ranges)."""

    selector: Expr
    arms: tuple[tuple[tuple[Lit | EnumLit | tuple[Lit, Lit], ...], tuple[Stmt, ...]], ...]
    orelse: tuple[Stmt, ...] = ()


@dataclass(frozen=True)
class While:
    """``WHILE c DO ... END_WHILE``."""

    cond: Expr
    body: tuple[Stmt, ...]


@dataclass(frozen=True)
class Repeat:
    """``REPEAT ... UNTIL c END_REPEAT``."""

    body: tuple[Stmt, ...]
    cond: Expr


@dataclass(frozen=True)
class FbCall:
    """``fb0(i := e, b := c, q => v, qb => w.n)`` of the prelude's ``FB_Pass`` (``q := i;
    qb := b;``); an input left out keeps its last value. With ``method``, ``v :=
    fb0.Acc(x := e);`` (or the call alone) of its METHOD ``Acc``: ``n`` (a VAR_INST)
    ``:= n + x``, ``t`` (a VAR, 1 at every call) ``:= t + 1``, the result ``n * t``, all
    DINT; ``x`` left out is 0."""

    i: Expr | None
    b: Expr | None
    q_to: str | None
    qb_to: tuple[str, int] | None
    method: bool = False


@dataclass(frozen=True)
class GlobalCall:
    """``v := FG(x := e);`` (or the call alone) of the program's FUNCTION ``fn``, which
    adds its DINT input to the global ``glob`` and returns the global's new value as a
    DINT: a VAR_GLOBAL written by another POU."""

    fn: str
    glob: str
    value: Expr
    q_to: str | None


@dataclass(frozen=True)
class RefAssign:
    """``r REF= v;`` (``r`` a ``REFERENCE TO`` the type of the variable ``v``)."""

    ref: str
    target: str


Stmt = (Assign | AssignBit | AssignPart | AssignIndex | If | For | Exit | Case | While | Repeat
        | FbCall | RefAssign | AssignAccess | GlobalCall)


@dataclass(frozen=True)
class EnumType:
    """``TYPE E : (A, B := 5, C) base; END_TYPE``: members with their value as written
    (None: the previous one plus 1, from 0); ``base`` None: none written (INT)."""

    name: str
    members: tuple[tuple[str, int | None], ...]
    base: str | None = None


@dataclass(frozen=True)
class StructType:
    """``TYPE S : STRUCT f : T := init; ... END_STRUCT END_TYPE``."""

    name: str
    fields: tuple[tuple[str, str, Lit | None], ...]


@dataclass
class Program:
    """Variables (name, type, initial literal) and a body, one FUNCTION_BLOCK.

    A type may be a subrange, ``INT(-20..50)``, or a one-dimensional array,
    ``ARRAY[-2..3] OF INT``, whose initial value is a list ``[1, 2(7), -3]`` (``n(v)``
    repeats ``v``; elements left out start at the type's initial value). The variables
    named in ``inputs`` are declared ``VAR_INPUT`` (the body assigns them as any other:
    TwinCAT allows it). A type may also be TIME, LTIME, TOD, DATE, DT, one of ``enums``
    or ``structs`` (an initial value ``(a := 1, s := (x := 2))``) or a multi-dimensional
    array ``ARRAY[1..2, 0..3] OF T`` (its list fills the elements row by row). The
    variables named in ``globals`` are declared in a ``VAR_GLOBAL`` before the block.
    """

    variables: list[tuple[str, str, Lit | None]] = field(default_factory=list)
    body: list[Stmt] = field(default_factory=list)
    inputs: set[str] = field(default_factory=set)
    globals: set[str] = field(default_factory=set)
    enums: list[EnumType] = field(default_factory=list)
    structs: list[StructType] = field(default_factory=list)
    #: The FUNCTIONs of :class:`GlobalCall`: name -> the global it adds to.
    global_functions: dict[str, str] = field(default_factory=dict)

    def types(self) -> dict[str, str]:
        """Type of each variable, as declared."""
        return {n: t for n, t, _ in self.variables}


def names_used(stmts: list[Stmt] | tuple[Stmt, ...]) -> set[str]:
    """Every variable the statements read or write."""
    out: set[str] = set()

    def expr(e: Expr | None) -> None:
        if isinstance(e, Var):
            out.add(e.name)
        elif isinstance(e, (BitRead, PartRead)):
            out.add(e.var)
        elif isinstance(e, Index):
            out.add(e.var)
            expr(e.index)
        elif isinstance(e, Access):
            out.add(e.var)
            steps(e.steps)
        elif isinstance(e, Unary):
            expr(e.operand)
        elif isinstance(e, Binary):
            expr(e.left)
            expr(e.right)
        elif isinstance(e, Call):
            for a in e.args:
                expr(a)

    def steps(path: tuple[Step, ...]) -> None:
        for step in path:
            for i in () if isinstance(step, str) else step:
                expr(i)

    for s in stmts:
        if isinstance(s, GlobalCall):
            out |= {s.fn, s.glob} | ({s.q_to} if s.q_to else set())
            expr(s.value)
        elif isinstance(s, AssignAccess):
            out.add(s.var)
            steps(s.steps)
            expr(s.value)
        elif isinstance(s, (Assign, AssignBit, AssignPart)):
            out.add(s.var)
            expr(s.value)
        elif isinstance(s, RefAssign):
            out |= {s.ref, s.target}
        elif isinstance(s, AssignIndex):
            out.add(s.var)
            expr(s.index)
            expr(s.value)
        elif isinstance(s, If):
            expr(s.cond)
            out |= names_used(s.then) | names_used(s.orelse)
        elif isinstance(s, For):
            out.add(s.var)
            expr(s.start)
            expr(s.end)
            expr(s.step)
            out |= names_used(s.body)
        elif isinstance(s, Case):
            expr(s.selector)
            for _, body in s.arms:
                out |= names_used(body)
            out |= names_used(s.orelse)
        elif isinstance(s, (While, Repeat)):
            expr(s.cond)
            out |= names_used(s.body)
        elif isinstance(s, FbCall):
            out.add("fb0")
            expr(s.i)
            expr(s.b)
            out |= {s.q_to} if s.q_to else set()
            out |= {s.qb_to[0]} if s.qb_to else set()
    return out


# -- printing ---------------------------------------------------------------------

#: IEC 61131-3 operator precedence, higher binds tighter (table 71): the unary
#: operators bind tighter than ``**``, which binds tighter than ``* / MOD``.
PRECEDENCE = {"OR": 1, "XOR": 2, "AND": 3, "=": 4, "<>": 4, "<": 5, ">": 5, "<=": 5,
              ">=": 5, "+": 6, "-": 6, "*": 7, "/": 7, "MOD": 7, "**": 8}
_UNARY = 9
_ATOM = 10


def _prec(e: Expr) -> int:
    if isinstance(e, Binary):
        return PRECEDENCE[e.op]
    if isinstance(e, Unary):
        return _UNARY
    if isinstance(e, Lit) and e.text.startswith("-"):
        return _UNARY  # a signed literal reads as a unary minus in an operand position
    return _ATOM


def expr_text(e: Expr) -> str:
    """ST text of ``e``: operands parenthesised where precedence needs it."""
    if isinstance(e, Lit):
        return e.text
    if isinstance(e, Var):
        return e.name
    if isinstance(e, BitRead):
        return f"{e.var}.{e.bit}"
    if isinstance(e, PartRead):
        return f"{e.var}.%{PART_PREFIXES[e.width]}{e.index}"
    if isinstance(e, Index):
        return f"{e.var}[{expr_text(e.index)}]"
    if isinstance(e, EnumLit):
        return f"{e.enum}.{e.member}"
    if isinstance(e, Access):
        return e.var + steps_text(e.steps)
    if isinstance(e, Call):
        return f"{e.name}({','.join(expr_text(a) for a in e.args)})"
    if isinstance(e, Unary):
        inner = expr_text(e.operand)
        if _prec(e.operand) <= _UNARY:
            inner = f"({inner})"
        text = f"-{inner}" if e.op == "-" else f"NOT {inner}"
        return f"({text})" if e.paren else text
    left, right = expr_text(e.left), expr_text(e.right)
    p = PRECEDENCE[e.op]
    if _prec(e.left) < p:
        left = f"({left})"
    if _prec(e.right) <= p:  # left-associative: a - (b - c) keeps its parentheses
        right = f"({right})"
    # Spaces only around word operators: blark's Earley parser costs per character.
    text = f"{left} {e.op} {right}" if e.op.isalpha() else f"{left}{e.op}{right}"
    return f"({text})" if e.paren else text


def steps_text(steps: tuple[Step, ...]) -> str:
    """``.f[i,j].g``."""
    return "".join(f".{s}" if isinstance(s, str) else
                   f"[{','.join(expr_text(i) for i in s)}]" for s in steps)


def _label_text(x: Lit | EnumLit | tuple[Lit, Lit]) -> str:
    if isinstance(x, tuple):
        return f"{x[0].text}..{x[1].text}"
    return expr_text(x)


def _stmt_lines(s: Stmt, indent: str) -> list[str]:
    if isinstance(s, GlobalCall):
        return [f"{indent}{s.q_to + ':=' if s.q_to else ''}{s.fn}(x:={expr_text(s.value)});"]
    if isinstance(s, AssignAccess):
        return [f"{indent}{s.var}{steps_text(s.steps)}:={expr_text(s.value)};"]
    if isinstance(s, Assign):
        return [f"{indent}{s.var}:={expr_text(s.value)};"]
    if isinstance(s, AssignBit):
        return [f"{indent}{s.var}.{s.bit}:={expr_text(s.value)};"]
    if isinstance(s, AssignPart):
        return [f"{indent}{s.var}.%{PART_PREFIXES[s.width]}{s.index}:={expr_text(s.value)};"]
    if isinstance(s, AssignIndex):
        return [f"{indent}{s.var}[{expr_text(s.index)}]:={expr_text(s.value)};"]
    if isinstance(s, Exit):
        return [f"{indent}EXIT;"]
    if isinstance(s, RefAssign):
        return [f"{indent}{s.ref} REF= {s.target};"]
    if isinstance(s, FbCall) and s.method:
        arg = f"x:={expr_text(s.i)}" if s.i is not None else ""
        return [f"{indent}{s.q_to + ':=' if s.q_to else ''}fb0.Acc({arg});"]
    if isinstance(s, FbCall):
        args = ([f"i:={expr_text(s.i)}"] if s.i is not None else []) + (
            [f"b:={expr_text(s.b)}"] if s.b is not None else []) + (
            [f"q=>{s.q_to}"] if s.q_to else []) + (
            [f"qb=>{s.qb_to[0]}.{s.qb_to[1]}"] if s.qb_to else [])
        return [f"{indent}fb0({','.join(args)});"]
    inner = indent + " "
    if isinstance(s, If):
        lines = [f"{indent}IF {expr_text(s.cond)} THEN"]
        for t in s.then:
            lines += _stmt_lines(t, inner)
        if s.orelse:
            lines.append(f"{indent}ELSE")
            for t in s.orelse:
                lines += _stmt_lines(t, inner)
        return [*lines, f"{indent}END_IF"]
    if isinstance(s, Case):
        lines = [f"{indent}CASE {expr_text(s.selector)} OF"]
        for labels, body in s.arms:
            text = ",".join(_label_text(x) for x in labels)
            lines.append(f"{indent}{text}:")
            for t in body:
                lines += _stmt_lines(t, inner)
        if s.orelse:
            lines.append(f"{indent}ELSE")
            for t in s.orelse:
                lines += _stmt_lines(t, inner)
        return [*lines, f"{indent}END_CASE"]
    if isinstance(s, While):
        lines = [f"{indent}WHILE {expr_text(s.cond)} DO"]
        for t in s.body:
            lines += _stmt_lines(t, inner)
        return [*lines, f"{indent}END_WHILE"]
    if isinstance(s, Repeat):
        lines = [f"{indent}REPEAT"]
        for t in s.body:
            lines += _stmt_lines(t, inner)
        return [*lines, f"{indent}UNTIL {expr_text(s.cond)}", f"{indent}END_REPEAT"]
    by = f" BY {expr_text(s.step)}" if s.step is not None else ""
    lines = [f"{indent}FOR {s.var}:={expr_text(s.start)} TO {expr_text(s.end)}{by} DO"]
    for t in s.body:
        lines += _stmt_lines(t, inner)
    return [*lines, f"{indent}END_FOR"]


#: Functions every program may call: ``F_T(x)`` returns its input ``x : T`` (a typed
#: input, where a 64-bit intermediate is narrowed); ``FLEN5(s)`` is the length of its
#: ``STRING[5]`` input (truncated there); ``FB_Pass`` copies its inputs to its outputs,
#: its METHOD ``Acc`` accumulates (see :class:`FbCall`).
PRELUDE = "".join(
    f"FUNCTION F_{t} : {t}\nVAR_INPUT x : {t}; END_VAR\nF_{t} := x;\nEND_FUNCTION\n"
    for t in INT_TYPES) + (
    "FUNCTION FLEN5 : INT\nVAR_INPUT s : STRING[5]; END_VAR\nFLEN5 := LEN(s);\n"
    "END_FUNCTION\n"
    "FUNCTION_BLOCK FB_Pass\nVAR_INPUT i : DINT; b : BOOL; END_VAR\n"
    "VAR_OUTPUT q : DINT; qb : BOOL; END_VAR\nq := i;\nqb := b;\nEND_FUNCTION_BLOCK\n"
    "METHOD Acc : DINT\nVAR_INPUT x : DINT; END_VAR\nVAR t : DINT := 1; END_VAR\n"
    "VAR_INST n : DINT; END_VAR\nn := n + x;\nt := t + 1;\nAcc := n * t;\nq := Acc;\n"
    "END_METHOD\n")


def program_text(p: Program, name: str = "FB_T") -> str:
    """The program as one FUNCTION_BLOCK whose state is its ``VAR_INPUT`` and ``VAR``
    sections."""
    lines = []
    for e in p.enums:
        members = ",".join(m if v is None else f"{m}:={v}" for m, v in e.members)
        lines.append(f"TYPE {e.name}:({members}){' ' + e.base if e.base else ''};END_TYPE")
    for s in p.structs:
        fields = "".join(f"{n}:{t}{'' if i is None else ':=' + i.text};"
                         for n, t, i in s.fields)
        lines.append(f"TYPE {s.name}:STRUCT {fields}END_STRUCT END_TYPE")
    for fn, glob in p.global_functions.items():
        lines.append(f"FUNCTION {fn}:DINT\nVAR_INPUT x:DINT;END_VAR\n{glob}:={glob}+x;\n"
                     f"{fn}:={glob};\nEND_FUNCTION")
    lines.append(f"FUNCTION_BLOCK {name}")
    for section, kind in (("VAR_GLOBAL", "global"), ("VAR_INPUT", "input"), ("VAR", "")):
        chosen = [v for v in p.variables
                  if ("global" if v[0] in p.globals else "input" if v[0] in p.inputs
                      else "") == kind]
        if section == "VAR_GLOBAL":  # before the block: a library's shared variables
            if chosen:
                lines.insert(len(lines) - 1, "VAR_GLOBAL\n" + "".join(
                    f"{n}:{t}{'' if i is None else ':=' + i.text};\n" for n, t, i in chosen)
                    + "END_VAR")
            continue
        if not chosen:
            continue
        lines.append(section)
        for n, t, init in chosen:
            if t == "FB_Pass":
                lines.append(f"{n}:FB_Pass;")
                continue
            lines.append(f"{n}:{t}{'' if init is None else ':=' + init.text};")
        lines.append("END_VAR")
    for s in p.body:
        lines += _stmt_lines(s, "")
    lines.append("END_FUNCTION_BLOCK")
    return "\n".join(lines) + "\n"
