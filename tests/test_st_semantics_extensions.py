"""ST semantics that programs use every day, as IEC 61131-3 and TwinCAT define them:
subrange types (bounds checked at compile and at run time), enumerations (anonymous,
typed with a base type and explicit values, ``E.Value``, converted to their base type,
``{attribute 'strict'}``), PROGRAM variables read and written by other POUs as
``prog.var``, indexing an instance's array output, assignments to a block's own
``VAR_INPUT``, a FUNCTION's ``VAR_OUTPUT``/``VAR_IN_OUT`` stored into an element, a
field, a bit or a global, and refusals that name the construct and the reason."""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext, FunctionBlock
from tests.st_helpers import compile_fb, library, run_body


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(text)
    return info.value.issues


def _fb(decls: str, body: str) -> str:
    return f"FUNCTION_BLOCK FB_T\n{decls}\n{body}\nEND_FUNCTION_BLOCK\n"


# -- subranges ------------------------------------------------------------------------

PERCENT = "TYPE Percent : INT(0..100); END_TYPE\n"


@functools.cache
def _percent_store() -> type[FunctionBlock]:
    """``r := x`` into a Percent (compiled once: a parse costs)."""
    return compile_fb(PERCENT + _fb("VAR_INPUT x : INT; END_VAR VAR_OUTPUT r : Percent; "
                                    "END_VAR", "r := 5;\nr := x;"))


@pytest.mark.parametrize("x", [0, 37, 100])
def test_a_subrange_holds_the_values_inside_its_bounds(x: int) -> None:
    b = _percent_store()("t")
    b.__dict__["x"] = x
    b.call(CycleContext())
    assert b.__dict__["r"] == x


@pytest.mark.parametrize("x", [-1, 101, 30000])
def test_a_store_outside_a_subrange_fails_at_run_time_naming_the_line(x: int) -> None:
    # IEC 61131-3: a value outside a subrange is an error.
    b = _percent_store()("t")
    b.__dict__["x"] = x
    with pytest.raises(StRuntimeError) as info:
        b.call(CycleContext())
    assert str(info.value) == f"test.st:5: value out of range: {x} outside INT(0..100)"


def test_a_store_that_cannot_leave_the_subrange_is_not_checked() -> None:
    text = PERCENT + _fb("VAR_INPUT w : WORD; x : INT; END_VAR VAR p, q : Percent; END_VAR",
                         "p := w MOD 101;\nq := x;")
    code = library(text).pou_sources["FB_T"]
    assert code.count("_rt_in_subrange(") == 1  # q := x only


def test_a_value_read_from_a_subrange_is_of_its_base_type() -> None:
    # The common type of MUX, the input of SHR, an operation's result: INT, not
    # INT(0..100) (found by the differential campaign).
    text = PERCENT + _fb("VAR p : Percent := 60; END_VAR VAR_OUTPUT a, b, c : INT; END_VAR",
                         "a := MUX(1, 7, p, BYTE#122);\nb := SHR(p, 7);\nc := p - 200;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["a"], b.__dict__["b"], b.__dict__["c"]) == (60, 0, -140)


def test_a_constant_is_checked_as_stored_narrowed_to_the_base_type() -> None:
    # -20 + LWORD#4 is an LWORD intermediate, 2**64 - 16, stored in a DINT as -16 (the
    # register rule, then the narrowing of any store): inside DINT(-20..-5). Found by
    # the differential campaign.
    b = run_body("VAR_OUTPUT u : DINT(-20..-5); END_VAR", "u := -20 + LWORD#4;")
    assert b.__dict__["u"] == -16


def test_constants_outside_a_subrange_are_compile_errors() -> None:
    text = PERCENT + _fb("VAR p : Percent; q : USINT(0..10) := 300; END_VAR",
                         "p := 101;\np := 100;")
    assert _issues(text) == [
        "test.st:3:18: value 300 (44 as USINT) outside the subrange USINT(0..10)",
        "test.st:4:6: value 101 outside the subrange INT(0..100)"]


def test_a_subrange_variable_starts_at_its_lower_bound() -> None:
    # IEC 61131-3: the default initial value of a subrange is its first (lower) limit.
    b = run_body("VAR_OUTPUT a : INT(1..10); b : INT(-5..5) := 2; c : INT(-5..5); END_VAR",
                 "")
    assert (b.__dict__["a"], b.__dict__["b"], b.__dict__["c"]) == (1, 2, -5)


def test_for_over_a_whole_subrange_runs_and_keeps_the_last_value() -> None:
    b = run_body("VAR_OUTPUT s : INT; last : INT; END_VAR VAR i : INT(1..10); END_VAR",
                 "FOR i := 1 TO 10 DO s := s + i; END_FOR\nlast := i;")
    assert (b.__dict__["s"], b.__dict__["last"]) == (55, 10)


def test_a_for_loop_that_leaves_the_subrange_fails() -> None:
    with pytest.raises(StRuntimeError,
                       match=re.escape("3: value out of range: 11 outside INT(1..10)")):
        run_body("VAR i : INT(1..10); END_VAR VAR_INPUT n : INT := 12; END_VAR",
                 "FOR i := 1 TO n DO ; END_FOR")


def test_a_bit_write_into_a_subrange_is_checked() -> None:
    decls = "VAR_OUTPUT u : USINT(0..15); END_VAR VAR_INPUT b : BOOL; END_VAR"
    assert run_body(decls, "u.3 := TRUE; u.1 := b;", b=True).__dict__["u"] == 10
    with pytest.raises(StRuntimeError, match=re.escape("128 outside USINT(0..15)")):
        run_body(decls, "u.7 := b;", b=True)


LAMP = PERCENT + """FUNCTION_BLOCK FB_Lamp
VAR_INPUT level : Percent; END_VAR
VAR_OUTPUT q : INT; END_VAR
q := level;
END_FUNCTION_BLOCK
"""


def test_a_subrange_input_refuses_a_constant_outside_it_and_checks_wired_values() -> None:
    text = LAMP + _fb("VAR lamp : FB_Lamp; END_VAR", "lamp(level := 150);")
    assert _issues(text) == ["test.st:9:15: value 150 outside the subrange INT(0..100)"]
    lamp = compile_fb(LAMP, "FB_Lamp")("l")
    lamp.__dict__["level"] = 250  # a wired value: the process image does not check it
    with pytest.raises(StRuntimeError, match=re.escape("250 outside INT(0..100)")):
        lamp.call(CycleContext())


@pytest.mark.parametrize(("decl", "message"), [
    ("x : INT(5..1);", "empty subrange INT(5..1)"),
    ("x : SINT(0..200);", "subrange SINT(0..200) outside its base type SINT"),
])
def test_bad_subrange_bounds_are_errors(decl: str, message: str) -> None:
    issues = _issues(_fb(f"VAR {decl} END_VAR", ""))
    assert len(issues) == 1 and issues[0].endswith(message)


# -- enumerations ------------------------------------------------------------------------

def test_an_anonymous_enumeration_counts_from_zero_and_converts_to_its_base() -> None:
    # IEC: values without an explicit value count on from 0; TwinCAT converts a value
    # to its base type (INT) where an integer is expected.
    b = run_body("VAR state : (IDLE, RUNNING, DONE); END_VAR VAR_OUTPUT n, m : INT; "
                 "q : BOOL; END_VAR",
                 "n := state;\nstate := DONE;\nm := state + 10;\nq := state = DONE;")
    assert (b.__dict__["n"], b.__dict__["m"], b.__dict__["q"]) == (0, 12, True)


COLOR = "TYPE E_Color : (Red := 1, Green := 5, Blue) DINT; END_TYPE\n"


def test_a_typed_enumeration_with_explicit_values_and_a_base_type() -> None:
    # TwinCAT: (a := 1, b := 5) DINT: the base type holds the values; a value without
    # one is the previous one plus 1; a variable starts at the first value.
    text = COLOR + _fb("VAR c, first : E_Color; END_VAR VAR_OUTPUT d, e, f, g : DINT; "
                       "q : BOOL; END_VAR",
                       "c := E_Color.Green;\nd := c * 100000;\nc := Blue;\ne := c;\n"
                       "f := first;\nq := c > E_Color.Green AND c <> Red;\n"
                       "g := MAX(c, 7) + MIN(c, first);")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["d"], d["e"], d["f"], d["q"], d["g"]) == (500000, 6, 1, True, 8)


def test_enumeration_values_in_the_operators_written_as_functions() -> None:
    # ADD(c, 2) is c + 2: the value converts to the base type as it does for the
    # operator (found by the differential test: MUL(e0, WORD#3, 9) was refused).
    text = COLOR + _fb("VAR c : E_Color := E_Color.Green; END_VAR "
                       "VAR_OUTPUT a, m, x, d : DINT; END_VAR",
                       "a := ADD(c, 2, 3);\nm := MUL(c, WORD#3);\nx := XOR(c, 3);\n"
                       "d := MOD(c, E_Color.Red + 1);")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["a"], d["m"], d["x"], d["d"]) == (10, 15, 6, 1)


def test_an_enumeration_value_compares_with_a_real() -> None:
    # Beside a real it is its base type's integer, as in ``c + 1.5`` (found by the
    # differential test: ``l0 < st.e`` was refused, "cannot compare LREAL with E").
    text = COLOR + _fb("VAR c : E_Color := E_Color.Green; l : LREAL := 4.5; END_VAR "
                       "VAR_OUTPUT p, q, e : BOOL; END_VAR",
                       "p := l < c;\nq := c > REAL#5.5;\ne := c = 5.0;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["p"], b.__dict__["q"], b.__dict__["e"]) == (True, False, True)


def test_enumeration_values_in_case_labels_and_between_variables() -> None:
    text = COLOR + "TYPE E_Other : (x, y); END_TYPE\n" + _fb(
        "VAR c, c2 : E_Color; END_VAR VAR_OUTPUT r, s : INT; END_VAR",
        "c := E_Color.Blue;\nc2 := c;\n"
        "CASE c2 OF E_Color#Green: r := 1; E_Color#Blue: r := 2; END_CASE\n"
        "CASE c OF Red, Green: s := 1; ELSE s := 3; END_CASE")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["r"], b.__dict__["s"]) == (2, 3)
    bad = COLOR + "TYPE E_Other : (x, y); END_TYPE\n" + _fb(
        "VAR c : E_Color; o : E_Other; END_VAR", "c := o;")
    assert _issues(bad) == ["test.st:5:6: type mismatch in assignment: expected E_Color, "
                            "found E_Other"]


def test_an_enumeration_port_has_its_base_type_and_takes_an_integer() -> None:
    from runtime.iec_types import IecType

    text = COLOR + _fb("VAR_INPUT c : E_Color; END_VAR VAR_OUTPUT d : DINT; END_VAR",
                       "IF c = E_Color.Blue THEN d := 1; END_IF\nc := 5;")
    cls = compile_fb(text)
    assert cls.ports()["c"].iec_type is IecType.DINT
    b = cls("t")
    b.__dict__["c"] = 6
    b.call(CycleContext())
    assert (b.__dict__["d"], b.__dict__["c"]) == (1, 5)


def test_a_strict_enumeration_refuses_arithmetic_and_integers() -> None:
    # TwinCAT, {attribute 'strict'}: arithmetic on its values and storing an integer
    # that is not one of them are compile errors.
    text = ("{attribute 'strict'}\nTYPE E_Mode : (Off, Auto, Manual); END_TYPE\n"
            + _fb("VAR m : E_Mode; n : INT; END_VAR",
                  "m := 1;\nn := m + 1;\nm := 7;\nn := m;"))
    issues = _issues(text)
    assert issues == [
        "test.st:6:6: operators do not apply to values of the strict enumeration E_Mode "
        "({attribute 'strict'})",
        "test.st:7:6: type mismatch in assignment: the strict enumeration E_Mode "
        "({attribute 'strict'}) takes only its own values, found ANY_INT"]


def test_enumeration_values_must_fit_the_base_type_and_be_unique() -> None:
    issues = _issues("TYPE E_A : (a := 300, b) SINT; END_TYPE\n"
                     "TYPE E_B : (x, y, x); END_TYPE\n")
    assert [i.split(": ", 1)[1] for i in issues] == [
        "enumeration value a = 300 outside its base type SINT",
        "enumeration value 'x' is given twice"]


def test_an_ambiguous_unqualified_value_asks_to_qualify_it() -> None:
    text = ("TYPE E_A : (Stop, Go); END_TYPE\nTYPE E_B : (Stop, Wait); END_TYPE\n"
            + _fb("VAR a : E_A; END_VAR", "a := Stop;"))
    assert _issues(text) == ["test.st:5:6: 'Stop' is a value of several enumerations "
                             "(E_A, E_B): qualify it as E_A.Stop"]


# -- PROGRAM variables from other POUs ---------------------------------------------------

PROGRAM = """PROGRAM P_Count
VAR_INPUT step : INT := 1; END_VAR
VAR_OUTPUT total : INT; END_VAR
VAR calls : INT; END_VAR
calls := calls + 1;
total := total + step;
END_PROGRAM
"""


def test_other_pous_read_write_and_call_a_program() -> None:
    text = PROGRAM + _fb("VAR_OUTPUT r, n : INT; END_VAR",
                         "P_Count();\nP_Count.step := 10;\nP_Count(step := P_Count.step * 2);"
                         "\nr := P_Count.total;\nn := P_Count.calls;")
    lib = library(text)
    prog = lib.block("P_Count")("main")  # the instance the project makes
    prog.call(CycleContext())
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    # the project's instance ran once (total 1), then twice from FB_T (1 + 20)
    assert (b.__dict__["r"], b.__dict__["n"]) == (22, 3)
    assert prog.__dict__["total"] == 22


def test_a_program_no_instance_was_made_of_is_made_on_first_use() -> None:
    lib = library(PROGRAM + _fb("VAR_OUTPUT r : INT; END_VAR", "P_Count();\nr := P_Count.total;"))
    cls = lib.block("P_Count")
    cls.st_instance = None  # type: ignore[attr-defined]
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    b.call(CycleContext())
    assert b.__dict__["r"] == 2


def test_a_program_output_and_unknown_variables_are_refused_by_name() -> None:
    issues = _issues(PROGRAM + _fb("VAR r : INT; END_VAR",
                                   "P_Count.total := 1;\nr := P_Count.nothing;"))
    assert issues == [
        "test.st:10:1: cannot assign to the output 'total' of the PROGRAM P_Count",
        "test.st:11:13: the PROGRAM P_Count has no variable 'nothing'"]


# -- an instance's array output, indexed ------------------------------------------------

def test_an_instance_array_output_is_indexed() -> None:
    text = """FUNCTION_BLOCK FB_Arr
VAR_OUTPUT out : ARRAY[1..3] OF INT; END_VAR
out[1] := 7; out[2] := 8; out[3] := 9;
END_FUNCTION_BLOCK
""" + _fb("VAR inst : FB_Arr; i : INT := 3; END_VAR VAR_OUTPUT r, s : INT; END_VAR",
          "inst();\nr := inst.out[2];\ns := inst.out[i];")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["r"], b.__dict__["s"]) == (8, 9)


# -- assignments to a block's own inputs -----------------------------------------------

def test_a_block_assigns_its_own_input() -> None:
    # TwinCAT allows it: the instance's input changes (until a caller sets it again).
    decls = "VAR_INPUT x : INT; lim : INT := 5; END_VAR VAR_OUTPUT r : INT; END_VAR"
    b = run_body(decls, "IF x > lim THEN x := lim; END_IF\nr := x * 2;", x=9)
    assert (b.__dict__["r"], b.__dict__["x"]) == (10, 5)


def test_a_caller_sees_the_input_an_instance_changed() -> None:
    text = """FUNCTION_BLOCK FB_Clamp
VAR_INPUT x : INT; END_VAR
IF x < 0 THEN x := 0; END_IF
END_FUNCTION_BLOCK
""" + _fb("VAR c : FB_Clamp; END_VAR VAR_OUTPUT r : INT; END_VAR", "c(x := -4);\nr := c.x;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert b.__dict__["r"] == 0


# -- a FUNCTION's outputs stored anywhere ------------------------------------------------

SPLIT = """FUNCTION F_Split : BOOL
VAR_INPUT v : INT; END_VAR
VAR_OUTPUT tens : INT; odd : BOOL; END_VAR
tens := v / 10;
odd := v MOD 2 = 1;
F_Split := TRUE;
END_FUNCTION
FUNCTION F_Inc : INT
VAR_IN_OUT x : INT; END_VAR
x := x + 1;
F_Inc := x;
END_FUNCTION
TYPE S_Pair : STRUCT a : INT; b : INT; END_STRUCT END_TYPE
VAR_GLOBAL g : INT; END_VAR
"""


def test_function_outputs_and_in_outs_go_into_elements_fields_bits_and_globals() -> None:
    text = SPLIT + _fb(
        "VAR arr : ARRAY[1..3] OF INT; s : S_Pair; ok : BOOL; k : INT := 2; END_VAR "
        "VAR_OUTPUT w : WORD; r1, r2, r3, r4, r5 : INT; END_VAR",
        "ok := F_Split(v := 47, tens => arr[k], odd => w.3);\n"
        "ok := F_Split(v := 91, tens => s.a, odd => w.0);\n"
        "ok := F_Split(v := 60, tens => g);\n"
        "r5 := F_Inc(x := arr[k]) + F_Inc(x := s.b);\n"
        "r1 := arr[2]; r2 := s.a; r3 := g; r4 := s.b;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["r1"], d["r2"], d["r3"], d["w"], d["r4"], d["r5"]) == (5, 9, 6, 9, 1, 6)


# -- refusals name the construct and the reason -----------------------------------------

REFUSED = [  # (declaration, statement, what the message says: construct and reason)
    ("x : INT;", "JMP skip;",
     "JMP is not supported: structured control flow only (IF, CASE, loops, EXIT)"),
    ("y AT %IX0.0 : BOOL;", "",
     "y AT %IX0.0: a located variable (AT %I, %Q, %M) is not supported: I/O is wired in "
     "the project's YAML, not by address"),
    ("", "r := F_Twice;", "the FUNCTION 'F_Twice' is used as a variable: call it, "
     "F_Twice(...)"),
    ("", "r := FB_Other;", "'FB_Other' is a FUNCTION_BLOCK type, not a variable: declare "
     "an instance and use that"),
    ("", "lbl: r := 1;",
     "a label is not supported: structured control flow only (IF, CASE, loops, EXIT)"),
    ("", "r := %IW0;", "a direct address (%IX, %QW, %MD) is not supported: I/O is wired "
     "in the project's YAML, not by address"),
    ("", "r REF= r;", "REF= needs a REFERENCE TO variable on its left, found INT"),
    ("o : FB_Other;", "o.Reset();", "FB_Other has no METHOD or ACTION 'Reset'"),
]


def test_a_refusal_names_the_construct_and_the_reason() -> None:
    decls = "".join(d for d, _, _ in REFUSED)
    text = ("FUNCTION F_Twice : INT\nVAR_INPUT a : INT; END_VAR\nF_Twice := 2 * a;\n"
            "END_FUNCTION\nFUNCTION_BLOCK FB_Other\nEND_FUNCTION_BLOCK\n"
            "FUNCTION_BLOCK FB_T\nVAR r : INT; " + decls + " END_VAR\n"
            "VAR_EXTERNAL g_missing : INT; END_VAR\n"
            + "\n".join(b for _, b, _ in REFUSED if b) + "\nEND_FUNCTION_BLOCK\n")
    messages = [i.split(": ", 1)[1] for i in _issues(text)]
    assert messages == [REFUSED[1][2], "VAR_EXTERNAL g_missing: there is no VAR_GLOBAL "
                        "g_missing", *(m for _, b, m in REFUSED if b)]


def test_a_global_the_external_names_is_used() -> None:
    text = "VAR_GLOBAL g_count : INT := 4; END_VAR\n" + _fb(
        "VAR_EXTERNAL g_count : INT; END_VAR VAR_OUTPUT r : INT; END_VAR",
        "g_count := g_count + 1;\nr := g_count;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert b.__dict__["r"] == 5


# -- the differential reference agrees on subranges and assigned inputs -----------------

def test_the_reference_and_the_compiler_agree_on_subrange_stores_and_inputs() -> None:
    from tests.st_reference.differential import Tally, compare_batch
    from tests.st_reference.program import Assign, Binary, For, Lit, Program, Var
    from tests.st_reference.semantics import StError, run

    inside = Program([("p", "INT", Lit("7")), ("u", "SINT(-3..9)", None),
                      ("i", "USINT(2..5)", None)],
                     [Assign("p", Binary("*", Var("p"), Lit("2"))),
                      Assign("u", Binary("MOD", Var("p"), Lit("10"))),
                      For("i", Lit("2"), Lit("5"), None, (Assign("u", Var("i")),))],
                     inputs={"p"})
    assert run(inside) == {"p": 14, "u": 5, "i": 5}  # i keeps 5: 6 is outside
    outside = Program([("p", "INT", Lit("7")), ("u", "SINT(-3..9)", None)],
                      [Assign("u", Binary("+", Var("p"), Lit("5")))], inputs={"p"})
    with pytest.raises(StError):
        run(outside)
    tally = Tally()
    compare_batch([inside, outside], tally)
    assert tally.compared == 2 and not tally.findings, tally.findings


def test_qualified_only_values_are_named_with_their_type() -> None:
    # TwinCAT, {attribute 'qualified_only'}: E.Value only; so an unqualified name means
    # the value of another enumeration that has it.
    enums = ("{attribute 'qualified_only'}\nTYPE E_A : (Stop, Go); END_TYPE\n"
             "TYPE E_B : (Wait, Stop); END_TYPE\n")
    text = enums + _fb("VAR a : E_A; b : E_B; END_VAR VAR_OUTPUT r, s : INT; END_VAR",
                       "a := E_A.Go;\nb := Stop;\nr := a;\ns := b;")
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["r"], b.__dict__["s"]) == (1, 1)
    assert _issues(enums + _fb("VAR a : E_A; END_VAR", "a := Go;")) == [
        "test.st:6:6: 'Go' is a value of E_A, which has {attribute 'qualified_only'}: name "
        "it E_A.Go"]


def test_a_program_named_in_the_project_is_the_one_other_blocks_read(tmp_path: Path) -> None:
    from io_config.project import load_project

    (tmp_path / "logic.st").write_text(PROGRAM + """FUNCTION_BLOCK FB_Read
VAR_OUTPUT total : INT; END_VAR
total := P_Count.total;
END_FUNCTION_BLOCK
""")
    project = tmp_path / "p.yaml"
    project.write_text("st_sources: [logic.st]\ntasks:\n  main: {interval_ms: 10}\n"
                       "variables:\n  out.total: {type: INT}\nblocks:\n"
                       "  counter: {type: P_Count}\n"
                       "  reader: {type: FB_Read, outputs: {total: out.total}}\n")
    specs = load_project(project).blocks
    counter = specs["counter"].cls("counter", specs["counter"].params)
    reader = specs["reader"].cls("reader", specs["reader"].params)
    for k in range(3):
        counter.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
    reader.call(CycleContext())
    assert reader.__dict__["total"] == 3
