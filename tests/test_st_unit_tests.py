"""``plc st test``: TcUnit suites compiled with their libraries and run on the virtual
clock; the log lines, the JUnit file, exit codes, timeouts; the pytest fixture.

The suites run on ``tests/st_tcunit_lite``, a stand-in for TcUnit with its public names
(``FB_TestSuite``, ``TEST``, ``AssertEquals_INT``, ``RUN``...) written here, and, when
``TCUNIT_DIR`` names a TcUnit checkout (its ``TcUnit/TcUnit`` library folder), on the
real library.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tools.cli import main
from tools.commands.st_test_report import CaseStatus, ReportReader
from tools.commands.st_test_runner import StTestSpec, StTestState, run_st_tests

ROOT = Path(__file__).resolve().parents[1]
LITE = ROOT / "tests" / "st_tcunit_lite"
EXAMPLE = ROOT / "examples" / "st_unit_tests"

pytest_plugins = ["pytester"]

_SUITE = """FUNCTION_BLOCK FB_Math_Test EXTENDS TcUnit.FB_TestSuite
Adds();
Fails();
Waits();
END_FUNCTION_BLOCK

METHOD Adds
TEST('Adds');
AssertEquals_INT(Expected := 4, Actual := 2 + 2, Message := 'sum');
TEST_FINISHED();
END_METHOD

METHOD Fails
TEST('Fails');
AssertEquals_DINT(Expected := 5, Actual := 4, Message := 'off by one');
AssertTrue(Condition := FALSE, Message := 'second failure is not counted');
TEST_FINISHED();
END_METHOD

METHOD Waits
VAR_INST
    Cycles : INT;
END_VAR
TEST('Waits');
Cycles := Cycles + 1;
IF Cycles >= LIMIT THEN
    AssertEquals_STRING(Expected := 'a', Actual := 'a', Message := 'text');
    TEST_FINISHED();
END_IF
END_METHOD

PROGRAM PRG_TEST
VAR
    MathTest : FB_Math_Test;
END_VAR
TcUnit.RUN();
END_PROGRAM
"""


def _suite(tmp_path: Path, limit: int = 3, text: str = _SUITE) -> Path:
    folder = tmp_path / "user"
    folder.mkdir(exist_ok=True)
    (folder / "tests.st").write_text(text, encoding="utf-8")
    (folder / "limit.st").write_text(
        f"VAR_GLOBAL CONSTANT\n    LIMIT : INT := {limit};\nEND_VAR\n", encoding="utf-8")
    return folder


def test_the_example_suite_passes_with_its_report() -> None:
    outcome = run_st_tests(StTestSpec([EXAMPLE], [LITE]))
    assert outcome.state is StTestState.PASSED, outcome.failures()
    assert outcome.exit_code == 0
    assert outcome.program == "PRG_TEST"
    suite = outcome.report.suites[0]
    assert suite.name == "PRG_TEST.CounterTest"
    assert [(c.name, c.status, c.asserts) for c in suite.cases] == [
        ("CountsRisingEdges", CaseStatus.PASS, 2), ("StopsAtLimit", CaseStatus.PASS, 2),
        ("ClampsToRange", CaseStatus.PASS, 2)]
    # The edge test needs 6 cycles: the run stops on TcUnit's closing summary line.
    assert outcome.cycles == 6
    assert outcome.log[-1] == "error: | ======================================"


def test_a_failed_assert_fails_the_run_with_tcunit_message(tmp_path: Path) -> None:
    outcome = run_st_tests(StTestSpec([_suite(tmp_path)], [LITE]))
    assert outcome.state is StTestState.FAILED and outcome.exit_code == 1
    assert ("error: FAILED TEST 'PRG_TEST.MathTest@Fails', EXP: 5, ACT: 4, MSG: off by one"
            in outcome.log)
    assert outcome.report.tests == 3 and outcome.report.failed == 1
    assert outcome.failures() == ["PRG_TEST.MathTest@Fails: off by one"]
    with pytest.raises(AssertionError, match="MathTest@Fails: off by one"):
        outcome.assert_passed()


def test_cli_prints_the_log_writes_junit_and_log_files(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    junit, log = tmp_path / "junit.xml", tmp_path / "tcunit.log"
    code = main(["st", "test", str(_suite(tmp_path)), "--library", str(LITE),
                 "--junit", str(junit), "--log", str(log)])
    out = capsys.readouterr().out.splitlines()
    assert code == 1
    assert "hint: | Test name=Adds" in out and "error: | Failed tests: 1" in out
    assert out[-1].startswith("plc st test: 3 test(s) in 1 suite(s), 1 failed, ")
    assert log.read_text(encoding="utf-8").splitlines() == out[:-1]
    root = ET.parse(junit).getroot()
    assert (root.get("tests"), root.get("failures")) == ("3", "1")
    cases = {c.get("name"): c for c in root.iter("testcase")}
    assert set(cases) == {"Adds", "Fails", "Waits"}
    failure = cases["Fails"].find("failure")
    assert failure is not None and failure.get("message") == "off by one"
    assert cases["Adds"].find("failure") is None


def test_compile_error_exits_2_with_file_line_col(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _suite(tmp_path)
    (folder / "broken.st").write_text("FUNCTION F : INT\nF := nothing;\nEND_FUNCTION\n",
                                      encoding="utf-8")
    junit = tmp_path / "junit.xml"
    code = main(["st", "test", str(folder), "--library", str(LITE), "--junit", str(junit)])
    captured = capsys.readouterr()
    assert code == 2
    assert f"{folder / 'broken.st'}:2:6: unknown identifier 'nothing'" in captured.err
    assert ET.parse(junit).getroot().find("testsuite/testcase/error") is not None


def test_a_test_that_never_finishes_times_out(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["st", "test", str(_suite(tmp_path, limit=1000)), "--library", str(LITE),
                 "--timeout-cycles", "50"])
    captured = capsys.readouterr()
    assert code == 1
    assert "did not report all test suites finished within 50 cycles" in captured.err
    assert captured.out.splitlines()[-1].startswith("plc st test: timed out, 50 cycle(s)")


def test_no_test_program_or_a_missing_path_is_a_usage_error(tmp_path: Path) -> None:
    text = _SUITE.replace("TcUnit.RUN();", "")
    outcome = run_st_tests(StTestSpec([_suite(tmp_path, text=text)], [LITE]))
    assert outcome.exit_code == 2
    assert "found none: name it with --program NAME" in outcome.errors[0]
    named = run_st_tests(StTestSpec([_suite(tmp_path, text=text)], [LITE],
                                    program="PRG_TEST", timeout_cycles=5))
    assert named.state is StTestState.TIMED_OUT  # RUN() is never called
    missing = run_st_tests(StTestSpec([tmp_path / "nowhere"], [LITE]))
    assert missing.exit_code == 2 and "no such file or folder" in missing.errors[0]


def test_report_reader_takes_tcunit_extended_results() -> None:
    reader = ReportReader()
    for line in ["| Test suite ID=0 'PRG_TEST.fbSuite'",
                 "| ID=0 number of tests=2, number of failed tests=1, duration=0.001",
                 "| Test name=T1", "| Test class name=PRG_TEST.fbSuite",
                 "| Test status=SKIP, number of asserts=0, duration=0",
                 "| Test name=T2", "| Test class name=PRG_TEST.fbSuite",
                 "| Test status=FAIL, number of asserts=3, duration=0.001",
                 "| Test assert message=too low", "| Test assert type=INT",
                 "| ==========TESTS FINISHED RUNNING==========", "| Test suites: 1",
                 "| Tests: 2", "| Failed tests: 1"]:
        reader.line(line)
    assert not reader.report.finished
    reader.line("| ======================================")
    r = reader.report
    assert r.finished and r.tests == 2 and r.failed == 1
    t1, t2 = r.suites[0].cases
    assert t1.status is CaseStatus.SKIP
    assert (t2.status, t2.asserts, t2.message, t2.assert_type) == (
        CaseStatus.FAIL, 3, "too low", "INT")


def test_pytest_fixture_runs_the_suites(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(test_user=f"""
def test_suites(plc_st_test):
    plc_st_test({str(EXAMPLE)!r}, libraries=[{str(LITE)!r}]).assert_passed()
""")
    pytester.runpytest("-p", "tools.pytest_plugin", "-p", "no:cacheprovider").assert_outcomes(
        passed=1)


TCUNIT = os.environ.get("TCUNIT_DIR", "")
needs_tcunit = pytest.mark.skipif(not TCUNIT or not Path(TCUNIT).is_dir(),
                                  reason="set TCUNIT_DIR to a TcUnit checkout")


@needs_tcunit
def test_the_real_tcunit_library_compiles_whole() -> None:
    from io_config.structured_text.st_folders import library_folder
    from tools.commands.st_survey import survey

    folder = Path(TCUNIT) / "TcUnit" / "TcUnit"
    assert library_folder(folder).namespace == "TcUnit"
    # Measured on TcUnit 1.3.2: 23 of 50 POUs before namespaces, 33 with the platform,
    # 50 with FB instances as values, FB_init arguments, FB_FormatString and SysFile.
    result = survey(folder)
    assert (result["compiled"], result["pous"]) == (50, 50)
    assert result["block_run_errors"] == []


@needs_tcunit
def test_the_example_suite_passes_on_the_real_tcunit() -> None:
    outcome = run_st_tests(StTestSpec([EXAMPLE], [Path(TCUNIT) / "TcUnit" / "TcUnit"]))
    assert outcome.state is StTestState.PASSED, (outcome.errors, outcome.failures())
    suite = outcome.report.suites[0]
    assert suite.name == "PRG_TEST.CounterTest"  # TcUnit takes the project name off
    assert [(c.name, c.status, c.asserts) for c in suite.cases] == [
        ("CountsRisingEdges", CaseStatus.PASS, 2), ("StopsAtLimit", CaseStatus.PASS, 2),
        ("ClampsToRange", CaseStatus.PASS, 2)]
    assert outcome.log[-1] == "error: | ======================================"


@needs_tcunit
def test_a_failed_assert_on_the_real_tcunit_with_junit(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """TcUnit logs every failed assert (both of ``Fails``) and counts the test once."""
    junit = tmp_path / "st-tests.xml"
    code = main(["st", "test", str(_suite(tmp_path)), "--library",
                 str(Path(TCUNIT) / "TcUnit" / "TcUnit"), "--junit", str(junit)])
    out = capsys.readouterr().out
    assert code == 1
    assert "error: FAILED TEST 'PRG_TEST.MathTest@Fails', EXP: 5, ACT: 4, MSG: off by one" \
        in out
    assert "error: FAILED TEST 'PRG_TEST.MathTest@Fails', EXP: TRUE, ACT: FALSE, MSG: " \
        "second failure is not counted" in out
    assert "error: | Failed tests: 1" in out
    assert "3 test(s) in 1 suite(s), 1 failed" in out
    root = ET.parse(junit).getroot()
    assert (root.get("tests"), root.get("failures")) == ("3", "1")
    cases = {c.get("name"): c for c in root.iter("testcase")}
    failure = cases["Fails"].find("failure")
    assert failure is not None and failure.get("message") == "off by one"
    assert failure.get("type") == "DINT"


_SEQUENCE_SUITES = """FUNCTION_BLOCK FB_A_Test EXTENDS TcUnit.FB_TestSuite
First();
Second();
END_FUNCTION_BLOCK

METHOD First
TEST_ORDERED('First');
AssertEquals_INT(Expected := 1, Actual := 1, Message := 'one');
TEST_FINISHED();
END_METHOD

METHOD Second
IF TEST_ORDERED('Second') THEN
    AssertEquals_STRING(Expected := 'b', Actual := 'c', Message := 'letters');
    TEST_FINISHED();
END_IF
END_METHOD

FUNCTION_BLOCK FB_B_Test EXTENDS TcUnit.FB_TestSuite
Later();
END_FUNCTION_BLOCK

METHOD Later
VAR_INST
    n : INT;
END_VAR
TEST('Later');
n := n + 1;
IF n = 3 THEN
    AssertTrue(Condition := IS_TEST_FINISHED('Later') = FALSE, Message := 'running');
    TEST_FINISHED_NAMED('Later');
END_IF
END_METHOD

PROGRAM PRG_TEST
VAR
    A : FB_A_Test;
    B : FB_B_Test;
END_VAR
TcUnit.RUN_IN_SEQUENCE();
END_PROGRAM
"""


@needs_tcunit
def test_run_in_sequence_and_ordered_tests_on_the_real_tcunit(tmp_path: Path) -> None:
    """RUN_IN_SEQUENCE, TEST_ORDERED, TEST_FINISHED_NAMED and IS_TEST_FINISHED, which the
    stand-in does not have: two suites one after the other."""
    folder = tmp_path / "seq"
    folder.mkdir()
    (folder / "suites.st").write_text(_SEQUENCE_SUITES, encoding="utf-8")
    outcome = run_st_tests(StTestSpec([folder], [Path(TCUNIT) / "TcUnit" / "TcUnit"]))
    assert outcome.state is StTestState.FAILED, outcome.errors
    assert [s.name for s in outcome.report.suites] == ["PRG_TEST.A", "PRG_TEST.B"]
    assert (outcome.report.tests, outcome.report.failed) == (3, 1)
    assert outcome.failures() == ["PRG_TEST.A@Second: letters"]
    assert "error: FAILED TEST 'PRG_TEST.A@Second', EXP: b, ACT: c, MSG: letters" \
        in outcome.log


_ASSERT_KINDS = """FUNCTION_BLOCK FB_Any_Test EXTENDS TcUnit.FB_TestSuite
AnyPasses();
AnyFails();
Arrays();
Reals();
Times();
END_FUNCTION_BLOCK

METHOD AnyPasses
VAR a : INT := 5; b : INT := 5; s : STRING := 'x'; s2 : STRING := 'x'; w : WORD := 16#ABCD; END_VAR
TEST('AnyPasses');
AssertEquals(Expected := a, Actual := b, Message := 'ints');
AssertEquals(Expected := s, Actual := s2, Message := 'strings');
AssertEquals(Expected := w, Actual := WORD#16#ABCD, Message := 'words');
TEST_FINISHED();
END_METHOD

METHOD AnyFails
VAR a : DINT := 7; b : DINT := 8; END_VAR
TEST('AnyFails');
AssertEquals(Expected := a, Actual := b, Message := 'dints differ');
TEST_FINISHED();
END_METHOD

METHOD Arrays
VAR x : ARRAY[1..3] OF INT := [1, 2, 3]; y : ARRAY[1..3] OF INT := [1, 9, 3]; END_VAR
TEST('Arrays');
AssertArrayEquals_INT(Expecteds := x, Actuals := y, Message := 'arrays');
TEST_FINISHED();
END_METHOD

METHOD Reals
TEST('Reals');
AssertEquals_LREAL(Expected := 1.0, Actual := 1.05, Delta := 0.1, Message := 'close');
AssertEquals_REAL(Expected := 1.0, Actual := 2.0, Delta := 0.1, Message := 'far');
TEST_FINISHED();
END_METHOD

METHOD Times
TEST('Times');
AssertEquals_TIME(Expected := T#1S, Actual := T#1000MS, Message := 'same time');
TEST_FINISHED();
END_METHOD

PROGRAM PRG_TEST
VAR
    AnyTest : FB_Any_Test;
END_VAR
TcUnit.RUN();
END_PROGRAM
"""


@needs_tcunit
def test_generic_array_real_and_time_asserts_on_the_real_tcunit(tmp_path: Path) -> None:
    """TcUnit's AssertEquals of ANY (the type class, size and bytes of its arguments),
    AssertArrayEquals_INT, AssertEquals_REAL/LREAL with their delta, AssertEquals_TIME."""
    folder = tmp_path / "kinds"
    folder.mkdir()
    (folder / "suite.st").write_text(_ASSERT_KINDS, encoding="utf-8")
    outcome = run_st_tests(StTestSpec([folder], [Path(TCUNIT) / "TcUnit" / "TcUnit"]))
    assert outcome.state is StTestState.FAILED, outcome.errors
    cases = {c.name: (c.status, c.asserts) for c in outcome.report.suites[0].cases}
    assert cases == {"AnyPasses": (CaseStatus.PASS, 3), "AnyFails": (CaseStatus.FAIL, 1),
                     "Arrays": (CaseStatus.FAIL, 1), "Reals": (CaseStatus.FAIL, 2),
                     "Times": (CaseStatus.PASS, 1)}
    assert sorted(outcome.failures()) == [
        "PRG_TEST.AnyTest@AnyFails: dints differ", "PRG_TEST.AnyTest@Arrays: arrays",
        "PRG_TEST.AnyTest@Reals: far"]
    assert "error: FAILED TEST 'PRG_TEST.AnyTest@Arrays', EXP: ARRAY[2] = 2, ACT: " \
        "ARRAY[2] = 9, MSG: arrays" in outcome.log
