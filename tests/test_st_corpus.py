"""The ST cross-check corpus (tests/st_corpus/cases): programs re-typed from other ST
compilers' test suites, each with the value IEC 61131-3 / TwinCAT gives; every case that
applies to our dialect must agree, and every case set aside must say why."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.st_corpus.runner import CASES_DIR, Case, Outcome, parse_cases, run_case

_CASES = [c for path in sorted(CASES_DIR.glob("*.st")) for c in parse_cases(path)]


@pytest.mark.parametrize("case", _CASES, ids=lambda c: f"{Path(c.file).stem}.{c.name}")
def test_corpus_case_agrees(case: Case) -> None:
    result = run_case(case)
    if result.outcome is Outcome.NOT_APPLICABLE:
        assert len(case.na) > 20, "a case set aside must say why"
        return
    assert result.outcome is Outcome.AGREES, result.detail


def test_the_corpus_is_not_empty_and_every_case_expects_something() -> None:
    assert len(_CASES) > 50
    for case in _CASES:
        assert case.na or case.expects or case.fails, case.name


def test_a_wrong_expectation_is_reported_with_both_values(tmp_path: Path) -> None:
    cases = tmp_path / "wrong.st"
    cases.write_text("(*@ case off_by_one *)\n(*@ expect main = 61 *)\n"
                     "FUNCTION main : DINT\nmain := 10 + 50;\nEND_FUNCTION\n", encoding="utf-8")
    result = run_case(parse_cases(cases)[0])
    assert result.outcome is Outcome.WRONG_VALUE
    assert "expected 61, got 60" in result.detail
