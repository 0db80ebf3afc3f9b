"""ST statements compiled to Python: assignments, IF/ELSIF/ELSE, CASE with ranges,
FOR/WHILE/REPEAT, EXIT, RETURN, FB instance calls (the project's TON and R_TRIG, and
ST blocks), FUNCTIONs with formal and positional arguments, structs, enums, arrays."""

from __future__ import annotations

import pytest

from io_config.structured_text.st_library import compile_text
from runtime.function_block import CycleContext
from tests.st_helpers import compile_fb, library, out, run_body


def test_assignment_chain_and_set_reset() -> None:
    b = run_body("VAR_OUTPUT a, b : INT; q : BOOL; END_VAR", "a := b := 7; q S= TRUE;")
    assert (b.__dict__["a"], b.__dict__["b"], b.__dict__["q"]) == (7, 7, True)
    b = run_body("VAR_OUTPUT q : BOOL := TRUE; END_VAR", "q R= TRUE;")
    assert b.__dict__["q"] is False


@pytest.mark.parametrize(("x", "expected"), [(-5, 1), (0, 2), (5, 3), (50, 4)])
def test_if_elsif_else(x: int, expected: int) -> None:
    body = """IF x < 0 THEN r := 1; ELSIF x = 0 THEN r := 2; ELSIF x < 10 THEN r := 3;
              ELSE r := 4; END_IF"""
    assert out("VAR_INPUT x : INT; END_VAR VAR_OUTPUT r : INT; END_VAR", body, x=x) == expected


@pytest.mark.parametrize(("x", "expected"), [(1, 10), (3, 20), (5, 20), (6, 30), (9, 30),
                                             (7, 30), (8, 99), (-1, 99)])
def test_case_with_values_lists_and_ranges(x: int, expected: int) -> None:
    body = """CASE x OF
                1: r := 10;
                2..5: r := 20;
                6, 7, 9: r := 30;
              ELSE r := 99;
              END_CASE"""
    assert out("VAR_INPUT x : INT; END_VAR VAR_OUTPUT r : INT; END_VAR", body, x=x) == expected


def test_case_on_an_enumeration() -> None:
    text = """TYPE E_State : (IDLE, RUNNING := 10, DONE); END_TYPE
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT r : INT; s : E_State; END_VAR
    s := E_State.RUNNING;
    CASE s OF
      IDLE: r := 1;
      RUNNING: r := 2;
      DONE: r := 3;
    END_CASE
    s := DONE;
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert (b.__dict__["r"], b.__dict__["s"]) == (2, 11)


def test_for_loops_with_steps_and_the_control_value_after() -> None:
    decls = "VAR_OUTPUT r, i2 : DINT; END_VAR VAR i : DINT; END_VAR"
    b = run_body(decls, "FOR i := 1 TO 10 DO r := r + i; END_FOR i2 := i;")
    assert (b.__dict__["r"], b.__dict__["i2"]) == (55, 11)
    assert out(decls, "FOR i := 10 TO 1 BY -3 DO r := r * 10 + i; END_FOR") == 10741
    assert out(decls, "FOR i := 5 TO 1 DO r := r + 1; END_FOR") == 0


def test_for_with_a_variable_step() -> None:
    decls = "VAR_OUTPUT r : DINT; END_VAR VAR i, s : DINT; END_VAR"
    assert out(decls, "s := -2; FOR i := 6 TO 0 BY s DO r := r + i; END_FOR") == 12


def test_while_repeat_and_exit() -> None:
    decls = "VAR_OUTPUT r : DINT; END_VAR VAR i : DINT; END_VAR"
    assert out(decls, "WHILE r < 100 DO r := r * 2 + 1; END_WHILE") == 127
    assert out(decls, "REPEAT r := r + 1; UNTIL r >= 5 END_REPEAT") == 5
    assert out(decls, "REPEAT r := r + 1; UNTIL TRUE END_REPEAT") == 1   # body runs once
    assert out(decls, "FOR i := 1 TO 100 DO IF i > 3 THEN EXIT; END_IF r := r + i; END_FOR"
               ) == 6
    assert out(decls, "WHILE TRUE DO r := r + 1; IF r = 4 THEN EXIT; END_IF END_WHILE") == 4


def test_return_leaves_the_block_and_keeps_what_was_assigned() -> None:
    b = run_body("VAR_OUTPUT r, s : INT; END_VAR", "r := 1; RETURN; s := 2;")
    assert (b.__dict__["r"], b.__dict__["s"]) == (1, 0)


def test_internal_state_persists_between_calls() -> None:
    b = run_body("VAR_OUTPUT r : INT; END_VAR VAR n : INT := 10; END_VAR",
                 "n := n + 1; r := n;", cycles=3)
    assert b.__dict__["r"] == 13
    b.reset()
    b.call(CycleContext())
    assert b.__dict__["r"] == 11


def test_standard_ton_and_r_trig_called_from_st_on_the_task_clock() -> None:
    decls = """VAR_INPUT go : BOOL; END_VAR
               VAR_OUTPUT q : BOOL; et : TIME; edges : INT; END_VAR
               VAR t : TON; trig : R_TRIG; END_VAR"""
    body = """t(IN := go, PT := T#50ms, Q => q, ET => et);
              trig(CLK := go);
              IF trig.Q THEN edges := edges + 1; END_IF"""
    cls = compile_fb(f"FUNCTION_BLOCK FB_T\n{decls}\n{body}\nEND_FUNCTION_BLOCK")
    b = cls("t")
    seen = []
    for k in range(8):
        b.__dict__["go"] = k >= 1
        b.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
        seen.append(b.__dict__["q"])
    assert seen == [False] * 6 + [True] * 2   # rose at 10 ms, Q at 60 ms
    assert b.__dict__["et"] == pytest.approx(0.05)
    assert b.__dict__["edges"] == 1


def test_counter_ctu_and_instance_inputs_keep_their_value() -> None:
    decls = "VAR_OUTPUT cv : INT; q : BOOL; END_VAR VAR c : CTU; n : INT; END_VAR"
    body = "n := n + 1; c(CU := (n MOD 2) = 0, PV := 3); cv := c.CV; q := c.Q;"
    b = run_body(decls, body, cycles=6)
    assert (b.__dict__["cv"], b.__dict__["q"]) == (3, True)


def test_st_fb_instances_and_outputs_with_arrow() -> None:
    text = """FUNCTION_BLOCK FB_Acc
    VAR_INPUT x : INT; END_VAR
    VAR_OUTPUT sum : INT; END_VAR
    sum := sum + x;
    END_FUNCTION_BLOCK
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT r, r2 : INT; END_VAR
    VAR a : FB_Acc; arr : ARRAY[1..3] OF FB_Acc; i : INT; END_VAR
    a(x := 2, sum => r);
    FOR i := 1 TO 3 DO arr[i](x := i); END_FOR
    r2 := arr[3].sum;
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    for _ in range(2):
        b.call(CycleContext())
    assert (b.__dict__["r"], b.__dict__["r2"]) == (4, 6)


def test_functions_with_formal_positional_and_default_arguments() -> None:
    text = """FUNCTION F_Lin : LREAL
    VAR_INPUT x : LREAL; k : LREAL := 2.0; d : LREAL; END_VAR
    VAR tmp : LREAL; END_VAR
    tmp := k * x;
    F_Lin := tmp + d;
    IF x < 0.0 THEN F_Lin := 0.0; RETURN; END_IF
    F_Lin := F_Lin + 0.5;
    END_FUNCTION
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT a, b, c, d : LREAL; END_VAR
    a := F_Lin(1.0, 3.0, 1.0);
    b := F_Lin(d := 1.0, x := 2.0);
    c := F_Lin(x := -1.0, d := 5.0);
    d := F_Lin(x := F_Lin(1.0, 1.0, 0.0), d := 0.0);
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext())
    got = [b.__dict__[k] for k in "abcd"]
    assert got == [4.5, 5.5, 0.0, 3.5]


def test_structs_arrays_and_value_semantics() -> None:
    text = """TYPE ST_Point : STRUCT x : LREAL := 1.0; y : LREAL; END_STRUCT END_TYPE
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT r1, r2, r3 : LREAL; n : INT; END_VAR
    VAR p, q : ST_Point; pts : ARRAY[0..2] OF ST_Point;
        m : ARRAY[1..2, 1..3] OF INT := [1, 2, 3, 4, 5, 6];
        v : ARRAY[0..4] OF INT := [2(7), 3(1)]; END_VAR
    p.y := 2.0;
    q := p;          (* a copy, not an alias *)
    p.y := 5.0;
    pts[1] := q;
    r1 := q.y; r2 := pts[1].x + pts[1].y; r3 := pts[0].x;
    n := m[2, 3] * 100 + v[1] * 10 + v[4];
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert [b.__dict__[k] for k in ("r1", "r2", "r3", "n")] == [2.0, 3.0, 1.0, 671]


def test_ports_params_arrays_and_initial_values() -> None:
    text = """FUNCTION_BLOCK FB_T
    VAR_INPUT
        {attribute 'parameter'}
        gain : LREAL := 2.0;
        x : ARRAY[1..3] OF LREAL;
        on : BOOL := TRUE;
    END_VAR
    VAR_OUTPUT y : ARRAY[0..2] OF LREAL; s : LREAL; END_VAR
    VAR i : INT; END_VAR
    FOR i := 1 TO 3 DO y[i - 1] := gain * x[i]; s := s + y[i - 1]; END_FOR
    END_FUNCTION_BLOCK"""
    cls = compile_fb(text)
    ports = cls.ports()
    assert ports["gain"].kind == "param" and ports["x"].shape == (3,)
    assert ports["y"].kind == "output" and ports["on"].default is True
    b = cls("t", {"gain": 3.0})
    b.__dict__["x"][:] = [1.0, 2.0, 3.0]
    b.call(CycleContext())
    assert list(b.__dict__["y"]) == [3.0, 6.0, 9.0] and b.__dict__["s"] == 18.0


def test_global_constants_and_var_constant() -> None:
    text = """VAR_GLOBAL CONSTANT N_MAX : INT := 4; END_VAR
    FUNCTION_BLOCK FB_T
    VAR CONSTANT K : INT := N_MAX * 2; END_VAR
    VAR a : ARRAY[0..N_MAX] OF INT; END_VAR
    VAR_OUTPUT r : INT; END_VAR
    a[N_MAX] := K;
    r := a[4];
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert b.__dict__["r"] == 8


def test_one_field_structure_initialiser_of_a_global() -> None:
    # blark reads ``(a := 5)`` in VAR_GLOBAL as an assignment in parentheses.
    text = """TYPE P : STRUCT a : INT; b : INT := 7; END_STRUCT END_TYPE
    VAR_GLOBAL g : P := (a := 5); END_VAR
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT r : INT; END_VAR
    r := g.a * 10 + g.b;
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext())
    assert b.__dict__["r"] == 57


def test_case_insensitive_names_and_generated_source_is_kept() -> None:
    lib = library("""FUNCTION_BLOCK FB_T
    VAR_INPUT In : INT; END_VAR VAR_OUTPUT Q : INT; END_VAR
    q := IN + in;
    END_FUNCTION_BLOCK""")
    b = lib.block("fb_t")("t")
    b.__dict__["In"] = 4
    b.call(CycleContext())
    assert b.__dict__["Q"] == 8
    assert "def call(self, ctx):" in lib.pou_sources["FB_T"]
    assert type(b).__name__ == "FB_T"


def test_plc_time_comes_from_the_task_context() -> None:
    b = run_body("VAR_OUTPUT now, dt : TIME; END_VAR", "now := PLC_TIME(); dt := "
                 "PLC_CYCLE_TIME();", cycles=3, dt_s=0.02)
    assert b.__dict__["now"] == pytest.approx(0.04) and b.__dict__["dt"] == 0.02


def test_program_is_a_block_too() -> None:
    lib = compile_text("PROGRAM P_Main\nVAR_OUTPUT n : INT; END_VAR\nn := n + 1;\nEND_PROGRAM")
    b = lib.block("P_Main")("main")
    b.call(CycleContext())
    assert b.__dict__["n"] == 1


def test_platform_function_supplied_in_python_by_pragma() -> None:
    text = """{attribute 'python' := 'tests.st_helpers:platform_scaled_time'}
    FUNCTION F_Scaled : LREAL
    VAR_INPUT k : LREAL; END_VAR
    END_FUNCTION
    FUNCTION_BLOCK FB_T
    VAR_OUTPUT r : LREAL; END_VAR
    r := F_Scaled(k := 10.0);
    END_FUNCTION_BLOCK"""
    b = compile_fb(text)("t")
    b.call(CycleContext(now_s=0.5))
    assert b.__dict__["r"] == 5.0


def test_exec_cost_is_python_level_no_interpreter_per_node() -> None:
    lib = library("FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : DINT; END_VAR\nr := r + 1;\n"
                  "END_FUNCTION_BLOCK")
    src = lib.pou_sources["FB_T"]
    assert "v_R = (((((v_R + 1)) + 2147483648) & 4294967295) - 2147483648)" in src


def test_continue_in_for_while_and_repeat() -> None:
    decls = "VAR_OUTPUT r, n : DINT; END_VAR VAR i : DINT; END_VAR"
    assert out(decls, "FOR i := 1 TO 10 DO IF i MOD 2 = 0 THEN CONTINUE; END_IF "
                      "r := r + i; END_FOR") == 25
    assert out(decls, "WHILE i < 10 DO i := i + 1; IF i > 3 THEN CONTINUE; END_IF "
                      "r := r + i; END_WHILE") == 6
    b = run_body(decls, "REPEAT n := n + 1; IF n < 5 THEN CONTINUE; END_IF r := r + 1; "
                        "UNTIL n >= 7 END_REPEAT")
    assert (b.__dict__["n"], b.__dict__["r"]) == (7, 3)


def test_for_control_value_after_exit_and_after_an_empty_loop() -> None:
    decls = "VAR_OUTPUT r : DINT; END_VAR VAR i : DINT; END_VAR"
    assert out(decls, "FOR i := 1 TO 10 DO IF i = 4 THEN EXIT; END_IF END_FOR r := i;") == 4
    assert out(decls, "FOR i := 5 TO 1 DO r := 99; END_FOR r := i;") == 5
    assert out(decls, "FOR i := 10 TO 0 BY -5 DO r := r + 1; END_FOR r := r * 100 + i;") \
        == 295


@pytest.mark.parametrize(("body", "value"), [
    # the end is compared before each pass (Beckhoff, "ST instruction FOR"): raised in
    # the body, the loop goes on to it (RuSTy's control_flow.rs has this case, 110)
    ("n := 2; FOR i := 1 TO n DO r := r + 1; n := 10; END_FOR", 10),
    ("n := 10; FOR i := 1 TO n DO r := r + 1; n := 3; END_FOR", 3),
    # the step is read after each pass
    ("s := 1; FOR i := 1 TO 20 BY s DO r := r * 100 + i; s := 5; END_FOR", 1061116),
    # the counter is the variable: a body that writes it moves the loop on
    ("FOR i := 1 TO 10 DO r := r + 1; i := i + 1; END_FOR", 5),
    ("FOR i := 1 TO 10 DO r := r + 1; IF i = 2 THEN i := 8; CONTINUE; END_IF END_FOR", 4),
    ("FOR i := 1 TO 10 DO r := r + 1; k := i; inc(x := i, y => i); END_FOR", 5),
])
def test_for_reads_end_step_and_counter_as_the_body_leaves_them(body: str, value: int) -> None:
    text = ("FUNCTION inc : BOOL VAR_INPUT x : DINT; END_VAR VAR_OUTPUT y : DINT; END_VAR "
            "y := x + 1; END_FUNCTION\n"
            "FUNCTION_BLOCK FB_T VAR_OUTPUT r : DINT; END_VAR VAR i, n, s, k : DINT; END_VAR\n"
            f"{body}\nEND_FUNCTION_BLOCK\n")
    block = library(text).block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == value


def test_for_over_a_variable_end_the_body_leaves_alone_keeps_its_end() -> None:
    decls = "VAR_OUTPUT r : DINT; END_VAR VAR i, n : DINT := 4; END_VAR"
    b = run_body(decls, "FOR i := 1 TO n DO r := r + i; END_FOR n := i;")
    assert (b.__dict__["r"], b.__dict__["_v_N"]) == (10, 5)


def test_for_over_a_global_end_that_a_call_in_the_body_raises() -> None:
    text = ("VAR_GLOBAL gN : DINT; END_VAR\n"
            "FUNCTION grow : BOOL IF gN < 6 THEN gN := gN + 1; END_IF grow := TRUE; END_FUNCTION\n"
            "FUNCTION_BLOCK FB_T VAR_OUTPUT r : DINT; END_VAR VAR i : DINT; END_VAR\n"
            "gN := 2; FOR i := 1 TO gN DO r := r + ABS(i); grow(); END_FOR\n"
            "END_FUNCTION_BLOCK\n")
    block = library(text).block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 21   # 1 + ... + 6: the end is read before each pass
