"""The differential test of the ST compiler: random well-typed programs, compiled and
run, must leave every variable as the independent reference evaluator
(tests/st_reference/semantics.py) computes it. A fixed-seed share runs here; the long
campaign is ``python -m tests.st_reference.campaign N``."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.st_reference.differential import Tally, compare_batch
from tests.st_reference.generator import programs
from tests.st_reference.program import Assign, Binary, Lit, Program, Var
from tests.st_reference.semantics import run


@settings(derandomize=True, max_examples=5, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.lists(programs(), min_size=6, max_size=6))
def test_compiled_st_agrees_with_the_reference(batch: list[Program]) -> None:
    tally = Tally()
    compare_batch(batch, tally)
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
    ("2#1010", 10, "ANY_INT"), ("8#17", 15, "ANY_INT"), ("LREAL#1.5E3", 1500.0, "LREAL")])
def test_the_reference_reads_literals_from_their_text(text: str, value: object,
                                                      type_: str) -> None:
    from tests.st_reference.semantics import literal
    assert literal(text) == (value, type_)
