"""The results of a TcUnit run read from its log lines, and the JUnit file for CI.

TcUnit reports through ``ADSLOGSTR``: with ``LogExtendedResults`` (its default) one
block per suite, ``| Test suite ID=0 'PRG.fbSuite'``, then per test ``| Test name=``,
``| Test class name=``, ``| Test status=PASS|FAIL|SKIP, number of asserts=N, ...``,
``| Test assert message=``, ``| Test assert type=``; then the totals between
``| ==========TESTS FINISHED RUNNING==========`` and a closing ``| =====...`` line.
"""

from __future__ import annotations

import enum
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

FINISHED_BANNER = "| ==========TESTS FINISHED RUNNING=========="
_CLOSING = re.compile(r"^\| =+$")
_SUITE = re.compile(r"^\| Test suite ID=(\d+) '(.*)'$")
_FIELD = re.compile(r"^\| Test (name|class name|status|assert message|assert type)=(.*)$")
_TOTAL = re.compile(r"^\| (Test suites|Tests|Successful tests|Failed tests|Duration): "
                    r"(.*)$")


class CaseStatus(enum.Enum):
    """A test's outcome as TcUnit prints it."""

    PASS = "PASS"
    FAIL = "FAIL"
    SKIP = "SKIP"


@dataclass
class TestCaseResult:
    """One test of a suite."""

    name: str
    class_name: str = ""
    status: CaseStatus = CaseStatus.PASS
    asserts: int = 0
    message: str = ""
    assert_type: str = ""


@dataclass
class TestSuiteResult:
    """One suite and its tests."""

    identity: int
    name: str
    cases: list[TestCaseResult] = field(default_factory=list)


@dataclass
class TcUnitReport:
    """What TcUnit's log said: suites, totals (``None`` until its summary came)."""

    suites: list[TestSuiteResult] = field(default_factory=list)
    totals: dict[str, str] = field(default_factory=dict)
    finished: bool = False
    failure_lines: list[str] = field(default_factory=list)

    @property
    def tests(self) -> int:
        """Number of tests, from the totals (else the tests listed)."""
        return _int(self.totals.get("Tests"), sum(len(s.cases) for s in self.suites))

    @property
    def failed(self) -> int:
        """Number of failed tests, from the totals (else those listed as FAIL)."""
        listed = sum(c.status is CaseStatus.FAIL for s in self.suites for c in s.cases)
        return _int(self.totals.get("Failed tests"), listed)


def _int(text: str | None, default: int) -> int:
    try:
        return int(str(text).strip())
    except ValueError:
        return default


class ReportReader:
    """Reads TcUnit's log lines one by one into a :class:`TcUnitReport`."""

    def __init__(self) -> None:
        self.report = TcUnitReport()
        self._in_totals = False

    def line(self, text: str) -> None:
        """Take one log line (its text, without the message type)."""
        r = self.report
        if text.startswith("FAILED TEST"):
            r.failure_lines.append(text)
            return
        if text == FINISHED_BANNER:
            self._in_totals = True
            return
        if self._in_totals:
            m = _TOTAL.match(text)
            if m:
                r.totals[m.group(1)] = m.group(2).strip()
            elif _CLOSING.match(text):
                r.finished = True
                self._in_totals = False
            return
        m = _SUITE.match(text)
        if m:
            r.suites.append(TestSuiteResult(int(m.group(1)), m.group(2)))
            return
        m = _FIELD.match(text)
        if not m or not r.suites:
            return
        suite = r.suites[-1]
        key, value = m.groups()
        if key == "name":
            suite.cases.append(TestCaseResult(value))
        elif suite.cases:
            case = suite.cases[-1]
            if key == "class name":
                case.class_name = value
            elif key == "status":
                status, _, rest = value.partition(",")
                case.status = CaseStatus(status.strip()) if status.strip() in \
                    CaseStatus._value2member_map_ else CaseStatus.FAIL
                n = re.search(r"number of asserts=(\d+)", rest)
                case.asserts = int(n.group(1)) if n else 0
            elif key == "assert message":
                case.message = value
            else:
                case.assert_type = value


def write_junit(report: TcUnitReport, path: str | Path, seconds: float,
                errors: list[str] | None = None) -> None:
    """A JUnit XML file of the run (the form GitHub Actions, GitLab and Jenkins read).

    Parameters
    ----------
    seconds
        Wall time of the run (s), compile included.
    errors
        Problems that stopped the run (compile errors, timeout): one failing test
        case ``plc st test`` holding them.
    """
    root = ET.Element("testsuites", name="plc st test", tests=str(report.tests),
                      failures=str(report.failed), time=f"{seconds:.3f}")
    for suite in report.suites:
        failed = sum(c.status is CaseStatus.FAIL for c in suite.cases)
        skipped = sum(c.status is CaseStatus.SKIP for c in suite.cases)
        el = ET.SubElement(root, "testsuite", name=suite.name, id=str(suite.identity),
                           tests=str(len(suite.cases)), failures=str(failed),
                           skipped=str(skipped))
        for case in suite.cases:
            tc = ET.SubElement(el, "testcase", name=case.name,
                               classname=case.class_name or suite.name,
                               assertions=str(case.asserts))
            if case.status is CaseStatus.FAIL:
                ET.SubElement(tc, "failure", message=case.message,
                              type=case.assert_type or "assertion").text = case.message
            elif case.status is CaseStatus.SKIP:
                ET.SubElement(tc, "skipped")
    if errors:
        el = ET.SubElement(root, "testsuite", name="plc st test", tests="1", errors="1")
        tc = ET.SubElement(el, "testcase", name="run", classname="plc st test")
        ET.SubElement(tc, "error", message=errors[0]).text = "\n".join(errors)
    ET.indent(root)
    Path(path).write_text(ET.tostring(root, encoding="unicode", xml_declaration=True)
                          + "\n", encoding="utf-8")
