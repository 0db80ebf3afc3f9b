"""The differential test of the ST compiler: random well-typed programs, compiled and
run, must leave every variable as the independent reference evaluator
(tests/st_reference/semantics.py) computes it. A fixed-seed share runs here; the long
campaign is ``python -m tests.st_reference.campaign N``."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.st_reference.differential import Tally, compare_batch
from tests.st_reference.generator import program_from_seed
from tests.st_reference.program import (
    Access,
    Assign,
    AssignAccess,
    Binary,
    Call,
    Case,
    EnumLit,
    EnumType,
    GlobalCall,
    Lit,
    Program,
    StructType,
    Var,
)
from tests.st_reference.semantics import run
from tests.st_reference.time_values import Undefined


@settings(derandomize=True, max_examples=4, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.lists(st.integers(0, 2**64 - 1), min_size=5, max_size=5, unique=True))
def test_compiled_st_agrees_with_the_reference(seeds: list[int]) -> None:
    # Distinct seeds: a program's types and globals are named by its seed, and a batch
    # is one library.
    tally = Tally()
    compare_batch([program_from_seed(s) for s in seeds], tally)
    assert not tally.findings, "\n\n".join(tally.findings)


def test_the_comparison_fails_on_a_wrong_compiled_value(monkeypatch: pytest.MonkeyPatch
                                                        ) -> None:
    # A reference that disagrees (+ read as -) must make the comparison report it.
    program = Program([("v0", "INT", Lit("5"))], [Assign("v0", Binary("+", Var("v0"),
                                                                      Lit("1")))])
    assert run(program)["v0"] == 6
    tally = Tally()
    compare_batch([program], tally)
    assert tally.compared == 1 and not tally.findings
    import tests.st_reference.differential as differential
    monkeypatch.setattr(differential, "run", lambda p: {"v0": 4})
    compare_batch([program], tally)
    assert len(tally.findings) == 1 and "v0: reference 4, compiled 6" in tally.findings[0]


@pytest.mark.parametrize(("text", "value", "type_"), [
    ("16#FF", 255, "ANY_INT"), ("BYTE#16#1_1", 17, "BYTE"), ("INT#-5", -5, "INT"),
    ("2#1010", 10, "ANY_INT"), ("8#17", 15, "ANY_INT"), ("LREAL#1.5E3", 1500.0, "LREAL"),
    # Counts as TwinCAT holds them: TIME ms, LTIME ns, TOD ms, DATE and DT s since 1970.
    ("T#1h2m", 3_720_000, "TIME"), ("TIME#1d_2h", 93_600_000, "TIME"),
    ("LT#1s2ms3us4ns", 1_002_003_004, "LTIME"), ("TOD#12:30:15.5", 45_015_500, "TOD"),
    ("TIME_OF_DAY#0:0:1", 1000, "TOD"), ("D#2020-01-02", 1_577_923_200, "DATE"),
    ("DT#2020-01-02-03:04:05", 1_577_934_245, "DT")])
def test_the_reference_reads_literals_from_their_text(text: str, value: object,
                                                      type_: str) -> None:
    from tests.st_reference.semantics import literal
    assert literal(text) == (value, type_)


#: A program of every newer kind: TIME, LTIME, DT/DATE/TOD, an enumeration with values
#: and a base type, nested structs with initial values, a copy then a write, an array of
#: structs, a multi-dimensional array, a global written by the block and by a FUNCTION.
_COMPOSITE = Program(
    variables=[
        ("t0", "TIME", Lit("T#1h2m")), ("n", "DINT", None), ("lt", "LTIME", Lit("LT#1s2ms3us")),
        ("e0", "E_One", None), ("s0", "S_Two", Lit("(x := 4, s := (a := 9), e := E_One.B)")),
        ("s1", "S_Two", None), ("m", "ARRAY[1..2, 0..3] OF INT", Lit("[1, 2, 3, 4(9)]")),
        ("sa", "ARRAY[0..1] OF S_One", Lit("[(a := 1, b := TRUE, t := T#2s), (a := 2)]")),
        ("x", "DINT", None), ("g0", "DINT", Lit("4")), ("sz", "UDINT", None),
        ("dt", "DT", Lit("DT#2020-02-03-04:05:06")), ("d", "DATE", None), ("tod", "TOD", None),
        ("q", "SINT", None)],
    body=[
        Assign("t0", Binary("+", Var("t0"), Binary("*", Lit("T#500ms"), Lit("3")))),
        Assign("n", Call("TIME_TO_DINT", (Var("t0"),))),
        Assign("x", Call("LTIME_TO_DINT", (Var("lt"),))),
        Assign("s1", Var("s0")), AssignAccess("s1", ("s", "a"), Lit("77")),
        AssignAccess("m", ((Lit("2"), Lit("3")),), Access("m", ((Lit("1"), Lit("1")),))),
        Assign("e0", EnumLit("E_One", "C")),
        AssignAccess("sa", ((Lit("1"),), "a"), Call("MUL", (Var("e0"), Lit("2")))),
        Case(Var("e0"), (((EnumLit("E_One", "C"),),
                          (Assign("g0", Binary("+", Var("g0"), Lit("100"))),)),)),
        Assign("sz", Call("SIZEOF", (Var("s0"),))),
        Assign("d", Call("DT_TO_DATE", (Var("dt"),))),
        Assign("tod", Call("DT_TO_TOD", (Var("dt"),))),
        GlobalCall("FG_c", "g0", Lit("30"), "q")],  # 134: -122 in the SINT
    globals={"g0"}, global_functions={"FG_c": "g0"},
    enums=[EnumType("E_One", (("A", None), ("B", 5), ("C", None)), "UINT")],
    structs=[StructType("S_One", (("a", "INT", Lit("3")), ("b", "BOOL", None),
                                  ("t", "TIME", Lit("T#1s")))),
             StructType("S_Two", (("x", "SINT", None), ("s", "S_One", None),
                                  ("arr", "ARRAY[0..1] OF DINT", Lit("[7, 8]")),
                                  ("e", "E_One", Lit("E_One.C"))))])


def test_the_reference_computes_the_newer_types_as_beckhoff_documents() -> None:
    v = run(_COMPOSITE)
    assert (v["t0"], v["n"], v["x"]) == (3_721_500, 3_721_500, 1_002_003_000)
    assert v["s0"] == {"x": 4, "s": {"a": 9, "b": False, "t": 1000}, "arr": [7, 8], "e": 5}
    assert v["s1"]["s"]["a"] == 77 and v["s0"]["s"]["a"] == 9  # a copy, not an alias
    assert v["m"] == [[1, 2, 3, 9], [9, 9, 9, 2]]  # row by row, the last index fastest
    assert v["sa"][1] == {"a": 12, "b": False, "t": 1000} and v["sa"][0]["t"] == 2000
    assert (v["e0"], v["g0"], v["q"]) == (6, 134, -122)
    # x64 pack mode 8: SINT at 0, S_One (a 0, b 2, t 4: 8 bytes, 4-aligned) at 4, the
    # array at 12, the UINT enumeration at 20, padded to 24.
    assert v["sz"] == 24
    assert (v["d"], v["tod"]) == (1_580_688_000, 14_706_000)


def test_compiled_st_agrees_on_the_newer_types() -> None:
    tally = Tally()
    compare_batch([_COMPOSITE], tally)
    assert tally.compared == 1 and not tally.findings, tally.findings


@pytest.mark.parametrize("body", [
    [Assign("t", Binary("-", Lit("T#1s"), Lit("T#2s")))],  # TwinCAT wraps, ours is -1 s
    [Assign("t", Binary("/", Lit("T#1s"), Lit("3")))],  # TwinCAT 333 ms, ours on the ns grid
    [Assign("t", Call("LTIME_TO_TIME", (Lit("LTIME#1ms5ns"),)))],
])
def test_a_time_outside_the_common_rule_is_not_compared(body: list[Assign]) -> None:
    program = Program([("t", "TIME", None)], list(body))
    with pytest.raises(Undefined):
        run(program)
    tally = Tally()
    compare_batch([program], tally)
    assert (tally.compared, tally.undefined) == (0, 1)
