"""JUnit XML of a compliance run, as CI servers read it (GitLab, Jenkins, GitHub Actions).

The shape is the one pytest's ``--junitxml`` writes (``<testsuites>`` holding one
``<testsuite>`` with ``<testcase classname= name= time=>`` and ``<failure message=>``
or ``<skipped message=>`` children). Here there is one test suite per task and one
test case per budget set in the YAML: the case fails when the measured figure exceeds
the budget, and its failure message carries both. A last suite, ``<project>.plc``,
holds the case ``state``: it fails when a run ended outside RUN.
"""

from __future__ import annotations

import datetime
import socket
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

from tools.compliance.budgets import BudgetResult, Verdict


def junit_tree(results: Sequence[BudgetResult], suite_prefix: str, wall_s: float,
               properties: Mapping[str, str],
               state_failures: Sequence[str] = ()) -> ET.ElementTree[ET.Element]:
    """Build the XML tree.

    Parameters
    ----------
    results
        Budget results (:func:`tools.compliance.budgets.evaluate`); unchecked figures (no
        budget) are left out, budgets without samples become skipped cases.
    suite_prefix
        Test suite names are ``<suite_prefix>.<task>`` (the project name).
    wall_s
        Real time the whole check took (s), shared among the suites.
    properties
        Run conditions (config, load, real-time settings granted) on every suite.
    state_failures
        Runs that did not end in RUN; the test case ``<suite_prefix>.plc.state``
        fails with them (it passes when empty).
    """
    root = ET.Element("testsuites", name="plc check-cycle")
    tasks: dict[str, list[BudgetResult]] = {}
    for r in results:
        tasks.setdefault(r.task, []).append(r)
    stamp = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    totals = {"tests": 0, "failures": 0, "skipped": 0}
    for task, items in tasks.items():
        checked = [r for r in items if r.verdict is not Verdict.UNCHECKED]
        failures = sum(r.verdict is Verdict.FAIL for r in checked)
        skipped = sum(r.verdict is Verdict.UNMEASURED for r in checked)
        suite = ET.SubElement(root, "testsuite", {
            "name": f"{suite_prefix}.{task}", "tests": str(len(checked)), "errors": "0",
            "failures": str(failures), "skipped": str(skipped),
            "time": f"{wall_s / max(1, len(tasks)):.3f}", "timestamp": stamp,
            "hostname": socket.gethostname(),
        })
        props = ET.SubElement(suite, "properties")
        for k, v in properties.items():
            ET.SubElement(props, "property", name=k, value=v)
        for r in checked:
            case = ET.SubElement(suite, "testcase", {
                "classname": f"{suite_prefix}.{task}", "name": r.spec.key, "time": "0.000"})
            if r.verdict is Verdict.FAIL:
                fail = ET.SubElement(case, "failure", message=r.message(),
                                     type="BudgetExceeded")
                fail.text = f"task {task}: {r.message()}"
            elif r.verdict is Verdict.UNMEASURED:
                ET.SubElement(case, "skipped", message=r.message())
            else:
                out = ET.SubElement(case, "system-out")
                out.text = r.message()
        if not checked:
            case = ET.SubElement(suite, "testcase", {
                "classname": f"{suite_prefix}.{task}", "name": "budgets", "time": "0.000"})
            ET.SubElement(case, "skipped", message=f"task {task} has no budgets in the YAML")
            suite.set("tests", "1")
            suite.set("skipped", "1")
            skipped += 1
        totals["tests"] += int(suite.get("tests", "0"))
        totals["failures"] += failures
        totals["skipped"] += skipped
    suite = ET.SubElement(root, "testsuite", {
        "name": f"{suite_prefix}.plc", "tests": "1", "errors": "0",
        "failures": "1" if state_failures else "0", "skipped": "0", "time": "0.000",
        "timestamp": stamp, "hostname": socket.gethostname()})
    case = ET.SubElement(suite, "testcase", {
        "classname": f"{suite_prefix}.plc", "name": "state", "time": "0.000"})
    if state_failures:
        fail = ET.SubElement(case, "failure", message=state_failures[0], type="PlcLeftRun")
        fail.text = "\n".join(state_failures)
    totals["tests"] += 1
    totals["failures"] += 1 if state_failures else 0
    for key, total in totals.items():
        root.set(key, str(total))
    root.set("errors", "0")
    root.set("time", f"{wall_s:.3f}")
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path: str | Path, results: Sequence[BudgetResult], suite_prefix: str,
                wall_s: float, properties: Mapping[str, str],
                state_failures: Sequence[str] = ()) -> None:
    """Write :func:`junit_tree` to ``path`` (UTF-8, with the XML declaration)."""
    tree = junit_tree(results, suite_prefix, wall_s, properties, state_failures)
    tree.write(path, encoding="utf-8", xml_declaration=True)
