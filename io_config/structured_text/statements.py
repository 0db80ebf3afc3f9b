"""Compile ST statements to indented Python lines, each tagged with its ST line.

``FOR`` with a constant step, whose body changes neither the end nor the control
variable, becomes a ``for`` over ``range`` (else a ``while`` loop that evaluates the end
before each pass and the step after it), the control variable ending one step past the
end as on a PLC;
``REPEAT`` runs its body once before the first test; ``EXIT`` is ``break``;
``CASE`` an ``if``/``elif`` chain on a temporary; an FB call sets the instance's
inputs, calls it with the task's ``ctx`` and copies its outputs (``=>``).
"""

from __future__ import annotations

import re
from typing import Any

from blark import transform as tf

from io_config.structured_text import int_ranges as ir
from io_config.structured_text.checked_store_code import part_store_value, subrange_of
from io_config.structured_text.construct_names import unsupported
from io_config.structured_text.conversion_code import convert_code
from io_config.structured_text.errors import StSemanticError
from io_config.structured_text.expressions import Expr, ExpressionCompiler
from io_config.structured_text.function_calls import instance_argument, no_property
from io_config.structured_text.inheritance import super_expr
from io_config.structured_text.library_namespaces import unqualified_call
from io_config.structured_text.methods import method_call
from io_config.structured_text.pointer_code import reference_assignment
from io_config.structured_text.pou_context import PouContext, position
from io_config.structured_text.program_access import program_expr
from io_config.structured_text.standard_calls import STANDARD_FUNCTIONS
from io_config.structured_text.types import (
    BOOL,
    ArrayType,
    Elementary,
    EnumType,
    FbType,
    StructType,
    is_scalar,
)

#: One generated line: (indent level, text, ST line).
Line = tuple[int, str, int]


class StatementCompiler:
    """Compiles the statement list of one POU body."""

    def __init__(self, ctx: PouContext, exprs: ExpressionCompiler, return_code: str) -> None:
        self.ctx = ctx
        self.exprs = exprs
        self.return_code = return_code
        self.lines: list[Line] = []
        self.loops: list[str] = []  # kinds of the enclosing loops, innermost last

    def block(self, stmts: Any, level: int) -> None:
        """Compile a StatementList (or None) at ``level``; ``pass`` when it is empty."""
        start = len(self.lines)
        for st in (getattr(stmts, "statements", None) or []):
            try:
                self.statement(st, level)
            except StSemanticError as err:
                self.ctx.report(err, st)
        if len(self.lines) == start:
            self.emit(level, "pass", stmts)

    def emit(self, level: int, text: str, node: Any) -> None:
        """Add one line at the ST line of ``node``."""
        line, _ = position(node)
        if not line and self.lines:
            line = self.lines[-1][2]
        self.lines.append((level, text, line))

    # -- statements ------------------------------------------------------------

    def statement(self, st: Any, level: int) -> None:
        """Compile one statement."""
        handler = getattr(self, f"_{type(st).__name__}", None)
        if handler is None:
            raise self.ctx.error(unsupported(st, "as a statement"), st)
        handler(st, level)

    def _AssignmentStatement(self, st: Any, level: int) -> None:
        targets = [self.exprs.lvalue(v, instance=len(st.variables) == 1)
                   for v in st.variables]
        first = targets[-1]
        if isinstance(first.type, FbType):
            self._instance_copy(first, st, level)
            return
        value = self._value_for(st.expression, first, st)
        if len(targets) == 1:
            self._store(first, value, level, st)
            return
        tmp = self.ctx.temp()
        self.emit(level, f"{tmp} = {value}", st)
        for t in targets:
            self._store(t, tmp, level, st)

    def _instance_copy(self, target: Expr, st: Any, level: int) -> None:
        """``a := b`` of FB instances (Beckhoff Infosys: an instance may be assigned
        another of the same type; its memory is copied)."""
        assert isinstance(target.type, FbType)
        e = self.exprs.expr(st.expression)
        if not isinstance(e.type, FbType) or e.type.name.upper() != \
                target.type.name.upper():
            raise self.ctx.error(f"type mismatch in assignment: expected an instance of "
                                 f"{target.type.name}, found {e.type}", st)
        self.emit(level, f"_rt_copy_instance({target.code}, {e.code})", st)

    def _value_for(self, node: Any, target: Expr, st: Any) -> str:
        t = target.type
        if isinstance(t, (ArrayType, StructType)):
            e = self.exprs.expr(node)
            # (str: an ARRAY OF INT is not an ARRAY OF INT(0..9), whose elements are checked)
            if (e.type != t or str(e.type) != str(t)) and e.type is not t:
                raise self.ctx.error(f"type mismatch in assignment: expected {t}, found "
                                     f"{e.type}", st)
            return e.code
        return self.exprs.as_type(node, t)

    def _store(self, target: Expr, value: str, level: int, st: Any) -> None:
        self.emit(level, store_code(target, value), st)

    def _ReferenceAssignmentStatement(self, st: Any, level: int) -> None:
        target, value = reference_assignment(self.exprs, st)
        self.emit(level, store_code(target, value), st)

    def _SetStatement(self, st: Any, level: int) -> None:
        target = self.exprs.lvalue(st.variable)
        cond = self.exprs.condition(st.expression, "S= needs BOOL")
        value = self.exprs.convert(Expr("True", BOOL, const=True), target.type, st, "S=")
        self.emit(level, f"if {cond}:", st)
        self.emit(level + 1, store_code(target, value), st)

    def _ResetStatement(self, st: Any, level: int) -> None:
        target = self.exprs.lvalue(st.variable)
        cond = self.exprs.condition(st.expression, "R= needs BOOL")
        value = self.exprs.convert(Expr("False", BOOL, const=False), target.type, st, "R=")
        self.emit(level, f"if {cond}:", st)
        self.emit(level + 1, store_code(target, value), st)

    def _IfStatement(self, st: Any, level: int) -> None:
        self.emit(level, f"if {self.exprs.condition(st.if_expression, 'IF condition')}:", st)
        self.block(st.statements, level + 1)
        for clause in st.else_ifs:
            try:
                cond = self.exprs.condition(clause.if_expression, "ELSIF condition")
            except StSemanticError as err:
                self.ctx.report(err, clause)
                cond = "False"
            self.emit(level, f"elif {cond}:", clause)
            self.block(clause.statements, level + 1)
        if st.else_clause is not None:
            self.emit(level, "else:", st.else_clause)
            self.block(st.else_clause.statements, level + 1)

    def _CaseStatement(self, st: Any, level: int) -> None:
        sel = self.exprs.rvalue(st.expression)
        if not ((isinstance(sel.type, Elementary) and sel.type.is_int)
                or isinstance(sel.type, EnumType)):
            raise self.ctx.error(f"type mismatch: CASE needs an integer or enumeration, found "
                                 f"{sel.type}", st.expression)
        tmp = self.ctx.temp()
        self.emit(level, f"{tmp} = {sel.code}", st)
        keyword = "if"
        for case in st.cases:
            tests: list[str] = []
            for m in case.matches:
                try:
                    tests.append(self._case_test(tmp, m))
                except StSemanticError as err:
                    self.ctx.report(err, case)
            self.emit(level, f"{keyword} {' or '.join(tests) or 'False'}:", case)
            self.block(case.statements, level + 1)
            keyword = "elif"
        if st.else_clause is not None:
            if keyword == "if":
                self.emit(level, "if True:", st.else_clause)
            else:
                self.emit(level, "else:", st.else_clause)
            self.block(st.else_clause.statements, level + 1)

    def _case_test(self, tmp: str, m: Any) -> str:
        if isinstance(m, tf.Subrange) or (hasattr(m, "start") and hasattr(m, "stop")):
            lo = self._case_const(m.start)
            hi = self._case_const(m.stop)
            return f"{lo} <= {tmp} <= {hi}"
        return f"{tmp} == {self._case_const(m)}"

    def _case_const(self, node: Any) -> int:
        e = self.exprs.rvalue(node)
        if e.const is None or not isinstance(e.const, int):
            raise self.ctx.error("expected a constant integer or enumeration value in a "
                                 "CASE label", node)
        return int(e.const)

    def _ForStatement(self, st: Any, level: int) -> None:
        """``FOR`` as TwinCAT runs it: the start is stored, then before each pass the
        control variable is compared with the end, evaluated again each time, and after
        each pass it is incremented by the step (evaluated then): a body that changes the
        end, the step or the control variable changes the loop. Unlike TwinCAT the next
        value is computed exactly (a 64-bit intermediate, not narrowed to the control
        variable's type), so that a step of -1 over an unsigned counter runs and every
        loop ends; ``BY -1`` over a USINT is -1, not 255. After a loop that ran to its
        end the control variable holds the first value past it (narrowed to its type);
        after EXIT, the value it had."""
        control = self.exprs.lvalue(st.control)
        if control.part is not None:
            raise self.ctx.error("a FOR control variable must be a whole variable, not a "
                                 "bit or a part of one", st.control)
        ct = control.type
        if not (isinstance(ct, Elementary) and ct.is_int):
            raise self.ctx.error(f"type mismatch: FOR needs an integer control variable, "
                                 f"found {ct}", st.control)
        start = self.exprs.as_type(st.from_, ct, "FOR start")
        # The start is stored first: the end and the step may read the control variable.
        self._store(control, start, level, st)
        end_e = self._for_bound(st.to, "FOR end", ct)
        step_e = self._for_bound(st.step, "FOR step", ct) if st.step is not None else None
        step_const = 1 if step_e is None else step_e.const
        if step_const == 0:
            raise self.ctx.error("FOR step must not be 0", st.step)
        body = " ".join(str(x) for x in (getattr(st.statements, "statements", None) or []))
        bounds = subrange_of(ct)
        # (A subrange control variable takes the checked path: each value is checked.)
        in_type = ir.within(end_e.int_range(), ir.type_range(ct)) and bounds is None
        fixed_end = end_e.const is not None or (
            isinstance(st.to, tf.SymbolicVariable) and not _writes(body, str(st.to))
            and not _calls_a_pou(body))
        if (step_const is not None and control.code.isidentifier() and in_type
                and fixed_end and not _writes(body, str(st.control))):
            # Nothing in the body changes the end or the control variable: Python's
            # range, every value of which lies between start and end, so in the type.
            end_code = end_e.code
            if end_e.const is None:
                end_code = self.ctx.temp()
                self.emit(level, f"{end_code} = {end_e.code}", st)
            step = repr(step_const)
            ran = self.ctx.temp()
            cmp = "<=" if step_const > 0 else ">="
            stop = f"{end_code} + 1" if step_const > 0 else f"{end_code} - 1"
            self.emit(level, f"{ran} = {control.code} {cmp} {end_code}", st)
            self.emit(level, f"for {control.code} in range({control.code}, {stop}, {step}):",
                      st)
            self.loops.append("for")
            self.block(st.statements, level + 1)
            self.loops.pop()
            self.emit(level, "else:", st)
            self.emit(level + 1, f"if {ran}:", st)
            # The last value is between the type's limit and the end: one step past it
            # needs the wrap only where it can leave the type (``FOR i := 0 TO 255``).
            t_lo, t_hi = ir.type_range(ct)
            e_lo, e_hi = end_e.int_range()
            last = (t_lo, e_hi) if step_const > 0 else (e_lo, t_hi)
            after = Expr(f"({control.code} + {step})", ct,
                         range=ir.add(last, (step_const, step_const)))
            self.emit(level + 2, f"{control.code} = "
                      f"{self.exprs.convert(after, ct, st, 'FOR')}", st)
            return
        current = self.exprs.rvalue(st.control).code
        value = self.ctx.temp()
        self.emit(level, f"{value} = {current}", st)
        if step_const is None:
            step = self.ctx.temp()
            assert step_e is not None
            self.emit(level, f"{step} = {step_e.code}", st)
            test = f"({value} <= {end_e.code}) if {step} > 0 else ({value} >= {end_e.code})"
        else:
            step = repr(step_const)
            test = f"{value} {'<=' if step_const > 0 else '>='} {end_e.code}"
        wide = Expr(value, ct, range=ir.SIGNED_64)
        narrow = self.exprs.convert(wide, ct, st, "FOR")
        self.emit(level, f"while {test}:", st)
        self._store(control, narrow, level + 1, st)
        # The increment follows the body however it ends (CONTINUE too; after EXIT the
        # value is not stored), reading the control variable the body may have changed.
        self.emit(level + 1, "try:", st)
        self.loops.append("for")
        self.block(st.statements, level + 2)
        self.loops.pop()
        self.emit(level + 1, "finally:", st)
        if step_const is None:
            assert step_e is not None
            self.emit(level + 2, f"{step} = {step_e.code}", st)
        self.emit(level + 2, f"{value} = {current} + {step}", st)
        self.emit(level, "else:", st)
        if bounds is None:
            self._store(control, narrow, level + 1, st)
            return
        # A subrange control variable keeps its last value when the first one past the
        # end is outside the subrange (IEC leaves the value after a loop open; storing
        # it would make every FOR over the whole subrange fail).
        plain = convert_code(value, ct, ct, None, ir.SIGNED_64)
        self.emit(level + 1, f"if {bounds[0]} <= {plain} <= {bounds[1]}:", st)
        self._store(control, plain, level + 2, st)

    def _for_bound(self, node: Any, what: str, ct: Elementary) -> Expr:
        """The end or step: an integer (or enumeration) intermediate, unnarrowed; a
        real is converted to the control variable's type, as TwinCAT does."""
        e = self.exprs.rvalue(node)
        if isinstance(e.type, EnumType) or (isinstance(e.type, Elementary) and e.type.is_int):
            return e
        if isinstance(e.type, Elementary) and e.type.is_real:
            return Expr(self.exprs.convert(e, ct, node, what), ct)
        raise self.ctx.error(f"type mismatch: {what} must be an integer, found {e.type}", node)

    def _WhileStatement(self, st: Any, level: int) -> None:
        self.emit(level, f"while {self.exprs.condition(st.expression, 'WHILE condition')}:",
                  st)
        self.loops.append("while")
        self.block(st.statements, level + 1)
        self.loops.pop()

    def _RepeatStatement(self, st: Any, level: int) -> None:
        cond = self.exprs.condition(st.expression, "UNTIL condition")
        # The body runs once before the first test; CONTINUE goes to the test.
        first = self.ctx.temp()
        self.emit(level, f"{first} = True", st)
        self.emit(level, f"while {first} or not {cond}:", st)
        self.emit(level + 1, f"{first} = False", st)
        self.loops.append("repeat")
        self.block(st.statements, level + 1)
        self.loops.pop()

    def _ExitStatement(self, st: Any, level: int) -> None:
        if not self.loops:
            raise self.ctx.error("EXIT outside a loop", st)
        self.emit(level, "break", st)

    def _ContinueStatement(self, st: Any, level: int) -> None:
        if not self.loops:
            raise self.ctx.error("CONTINUE outside a loop", st)
        self.emit(level, "continue", st)

    def _ReturnStatement(self, st: Any, level: int) -> None:
        self.emit(level, self.return_code, st)

    def _NoOpStatement(self, st: Any, level: int) -> None:
        self.exprs.rvalue(st.variable)
        self.emit(level, "pass", st)

    def _FunctionCallStatement(self, st: Any, level: int) -> None:
        st = unqualified_call(self.ctx, st)
        name = st.name
        base = super_expr(self.ctx, name) if isinstance(name, tf.SimpleVariable) else None
        if base is not None:  # ``SUPER^()``: the body of the block this one extends
            if st.parameters:
                raise self.ctx.error("SUPER^() takes no arguments: set the inputs, then "
                                     "call it", st)
            self.emit(level, f"{base.code}.call(ctx)", st)
            return
        prog = program_expr(self.ctx, str(name.name).upper()) if isinstance(
            name, tf.SimpleVariable) and str(name.name).upper() not in self.ctx.scope else None
        if prog is not None:  # ``prog(...)``: a PROGRAM called from another POU
            self._fb_call(prog, st, level)
            return
        method = method_call(self.exprs, st) if isinstance(
            name, tf.MultiElementVariable) else None
        if method is not None:  # ``inst.M(...)``, ``THIS^.M(...)``: its result unused
            self.emit(level, method.code, st)
            return
        called = isinstance(name, tf.SimpleVariable) and str(name.name).upper() not in \
            self.ctx.scope and str(name.name).upper() not in self.ctx.library.globals
        if isinstance(name, (tf.SimpleVariable, tf.MultiElementVariable)) and not called:
            try:
                target = self.exprs.expr(name)
            except StSemanticError:
                if isinstance(name, tf.MultiElementVariable) and isinstance(
                        name.elements[-1], tf.FieldSelector):
                    raise self.ctx.error(f"cannot call {name}: it is no METHOD or ACTION "
                                         "of an FB instance or interface", st) from None
                raise
            if isinstance(target.type, FbType):
                self._fb_call(target, st, level)
                return
        if isinstance(name, tf.SimpleVariable):
            e = self.exprs.call(st)
            self.emit(level, e.code, st)
            return
        raise self.ctx.error(f"cannot call {name}: it is neither an FB instance, a METHOD "
                             "or ACTION of one nor a FUNCTION", st)

    def _fb_call(self, inst: Expr, st: Any, level: int) -> None:
        fb = inst.type
        assert isinstance(fb, FbType)
        d = self.ctx.temp()
        self.emit(level, f"{d} = {inst.code}.__dict__", st)
        after: list[str] = []
        for p in st.parameters:
            if p.name is None:
                raise self.ctx.error(f"an FB call needs formal arguments (NAME := value), "
                                     f"{fb.name} was given a positional one", p)
            pname = str(p.name.name)
            port = fb.ports.get(pname.upper())
            if port is None:
                raise self.ctx.error(f"{fb.name} has no input or output {pname!r}", p)
            if isinstance(p, tf.OutputParameterAssignment):
                if port.kind != "output":
                    raise self.ctx.error(f"{pname!r} of {fb.name} is not an output", p)
                if p.value is None:
                    continue
                target = self.exprs.lvalue(p.value)
                src = Expr(f"{d}[{port.name!r}]", port.type,
                           numpy=isinstance(port.type, ArrayType))
                if is_scalar(port.type) and src.numpy:
                    src = Expr(f"{src.code}", port.type)
                value = self.exprs.convert(src, target.type, p, f"output {pname}")
                if p.inverted:
                    value = f"(not {value})"
                after.append(store_code(target, value))
                continue
            if port.kind == "output":
                raise self.ctx.error(f"{pname!r} of {fb.name} is an output: use {pname} => "
                                     "variable", p)
            if port.kind == "inout" and isinstance(port.type, FbType):
                # An instance by reference: of the type, or of a block that extends it.
                ref = instance_argument(self.exprs, p.value, port.type, pname)
                self.emit(level, f"{d}[{port.name!r}] = {ref}", p)
                continue
            if port.kind == "inout":
                target = self.exprs.lvalue(p.value)
                no_property(self.ctx, target, p)
                if target.type != port.type and not (is_scalar(port.type) and is_scalar(
                        target.type)):
                    raise self.ctx.error(f"type mismatch for VAR_IN_OUT {pname}", p)
                self.emit(level, f"{d}[{port.name!r}] = {target.code}", p)
                if is_scalar(port.type):
                    after.append(f"{target.code} = {d}[{port.name!r}]")
                continue
            value = self.exprs.as_type(p.value, port.type, f"input {pname}")
            if isinstance(port.type, ArrayType):
                self.emit(level, f"{d}[{port.name!r}][...] = {value}", p)
            else:
                self.emit(level, f"{d}[{port.name!r}] = {value}", p)
        self.emit(level, f"{inst.code}.call(ctx)", st)
        for text in after:
            self.emit(level, text, st)


def store_code(target: Expr, value: str) -> str:
    """One Python statement that stores ``value`` (already of the target's type) in
    ``target``. A bit ``x.n`` or part ``x.%B1`` is a read-modify-write of ``x``: the
    other bits stay."""
    t = target.type
    if target.deref:  # p^ of an elementary type: through the pointer
        if target.part is not None:  # a bit of it: read, modify, write
            value = part_store_value(target.code, target.part, value)
        return f"_rt_store({target.deref}, {value})"
    if target.setter:  # a PROPERTY: its SET (a copy of an array or a struct)
        return f"{target.setter}(ctx, {value if is_scalar(t) else f'_copy.deepcopy({value})'})"
    if target.part is not None:
        return f"{target.code} = {part_store_value(target.code, target.part, value)}"
    if isinstance(t, ArrayType):
        if not target.numpy and not (target.var and target.var.port):
            return f"{target.code}[:] = _copy.deepcopy({value})[:]"
        return f"{target.code}[...] = {value}"
    if isinstance(t, StructType):
        return f"{target.code}.assign({value})"
    return f"{target.code} = {value}"


def _writes(body: str, name: str) -> bool:
    """Whether the text of a FOR body may change the variable ``name`` (assigned, an
    output ``=> name``, set or reset, or passed whole to a call, perhaps to a
    VAR_IN_OUT): a conservative look at the text, which only decides whether the loop can
    take Python's ``range``."""
    n = re.escape(name)
    return re.search(rf"(?<![\w.])(?:{n}\s*(?::=|S=|R=|REF=)|=>\s*{n}\b"
                     rf"|[(,]\s*(?:\w+\s*:=\s*)?{n}\s*[,)])", body, re.IGNORECASE) is not None


#: Words that may stand before a parenthesis in a FOR body without calling a POU.
_NOT_POU_CALLS = frozenset(["IF", "ELSIF", "WHILE", "UNTIL", "CASE", "OF", "TO", "BY", "DO",
                            "THEN", "RETURN", "AND_THEN", "OR_ELSE"]) | STANDARD_FUNCTIONS
_CONVERSION_CALL = re.compile(r"^(?:\w+_)?TO_\w+$", re.IGNORECASE)


def _calls_a_pou(body: str) -> bool:
    """Whether the text of a FOR body calls anything but a standard function (a POU, a
    method or an action may change a global or a member that is the loop's end)."""
    for name in re.findall(r"([A-Za-z_][\w.^]*)\s*\(", body):
        key = name.upper()
        if key not in _NOT_POU_CALLS and not _CONVERSION_CALL.match(key):
            return True
    return False
