"""``plc check-cycle``: budgets by name, warm-up, repeats, JUnit XML (parsed), the plot."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import junitparser
import pytest

from io_config.builder import build_plc
from runtime.clock import VirtualClock
from runtime.task import Task, TaskConfig
from tools.cli import main
from tools.compliance.budgets import BUDGETS, Verdict, evaluate, passed
from tools.compliance.check_cycle import _install_warmup
from tools.run.project_loading import load

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]
DEMO = str(ROOT / "io_config" / "demo_standard_blocks.yaml")
CONVEYOR = str(ROOT / "io_config" / "conveyor_demo.yaml")


def _stats(exec_p99: float, lateness_max: float, n_overruns: int, lateness_count: int = 10,
           **budgets: float | int) -> dict[str, Any]:
    summary = {"count": 10, "p50": exec_p99 / 2, "p99": exec_p99, "max": exec_p99}
    return {
        "exec_ms": summary,
        "lateness_ms": {"count": lateness_count, "p50": 0.0, "p99": lateness_max,
                        "max": lateness_max},
        "jitter_ms": {"count": lateness_count, "p50": 0.0, "p99": 0.1, "max": 0.1},
        "overruns": n_overruns, "watchdog_trips": 0, "budgets": budgets,
    }


def test_every_budget_is_checked_by_name() -> None:
    run = {"main": _stats(2.0, 0.5, 1, exec_p99_ms=1.5, lateness_max_ms=1.0, overruns=0)}
    results = {r.spec.key: r for r in evaluate([run])}
    assert set(results) == {b.key for b in BUDGETS}
    assert results["exec_p99_ms"].verdict is Verdict.FAIL
    assert results["exec_p99_ms"].message() == "exec p99 2.000 ms > budget 1.500 ms"
    assert results["lateness_max_ms"].verdict is Verdict.PASS
    assert results["overruns"].verdict is Verdict.FAIL
    assert results["overruns"].message() == "overruns 1 > budget 0"
    assert results["exec_max_ms"].verdict is Verdict.UNCHECKED
    assert not passed(list(results.values()))


def test_repeats_judge_the_worst_run_and_give_the_spread() -> None:
    runs = [{"main": _stats(v, 0.2, 0, exec_p99_ms=1.0)} for v in (0.5, 1.2, 0.7)]
    r = next(r for r in evaluate(runs) if r.spec.key == "exec_p99_ms")
    assert r.values == (0.5, 1.2, 0.7)
    assert r.measured == 1.2
    assert r.spread == (0.5, 0.7, 1.2)
    assert r.verdict is Verdict.FAIL
    assert "worst of 3 runs: 0.500, 1.200, 0.700" in r.message()


def test_a_budget_without_samples_is_unmeasured_not_passed() -> None:
    run = {"main": _stats(0.5, 0.0, 0, lateness_count=0, lateness_p99_ms=1.0)}
    r = next(r for r in evaluate([run]) if r.spec.key == "lateness_p99_ms")
    assert r.verdict is Verdict.UNMEASURED
    assert passed([r])


def test_jitter_is_the_start_to_start_deviation() -> None:
    task = Task(TaskConfig("t", interval_s=0.01), [], [], lambda f: None)
    task.warmup_cycles = 0  # count from the first cycle here
    # Starts late by 0, 0.2, 0.2, 1.0 ms: start-to-start deviations 0.2, 0, 0.8 ms.
    for i, late_ms in enumerate((0.0, 0.2, 0.2, 1.0)):
        task.run_cycle(i * 0.01, late_ms * 1e-3, virtual=False, logic=True)
    st = task.stats()["jitter_ms"]
    assert st["count"] == 3
    assert st["max"] == pytest.approx(0.8, abs=1e-6)
    assert st["min"] == pytest.approx(0.0, abs=1e-6)
    task.reset_stats()
    assert task.stats()["jitter_ms"]["count"] == 0
    assert task.cycles == 4


def test_new_budget_keys_load_from_yaml(tmp_path: Path) -> None:
    project = load(DEMO, ["tasks.main.budgets.jitter_p99_ms=0.5",
                          "tasks.main.budgets.watchdog_trips=0"])
    plc = build_plc(project, VirtualClock())
    b = plc.tasks[0].config.budgets
    assert (b.jitter_p99_ms, b.watchdog_trips) == (0.5, 0)
    assert main(["validate", DEMO, "--set", "tasks.main.budgets.jitter_p99_ms=-1"]) == 2


def test_warmup_cycles_are_left_out() -> None:
    plc = build_plc(load(DEMO), VirtualClock())
    main_task = plc.tasks[0]
    _install_warmup(main_task, 7)
    plc.run(0.3)  # 30 cycles of the 10 ms task
    plc.close()
    assert main_task.cycles == 30
    assert main_task.stats()["exec_ms"]["count"] == 23


def _junit(path: Path) -> dict[str, junitparser.TestCase]:
    xml = junitparser.JUnitXml.fromfile(str(path))
    cases: dict[str, junitparser.TestCase] = {}
    for suite in xml:
        for case in suite:
            cases[f"{case.classname}.{case.name}"] = case
    return cases


def test_check_cycle_junit_failure_carries_measured_and_budget(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    junit, report = tmp_path / "cc.xml", tmp_path / "cc.json"
    # exec max 0 ms cannot hold (a cycle takes time); the generous budgets must hold.
    code = main(["check-cycle", DEMO, "--cycles", "20", "--warmup", "3", "--quiet",
                 "--set", "tasks.main.budgets.exec_max_ms=0",
                 "--set", "tasks.main.budgets.exec_p99_ms=1000",
                 "--set", "tasks.main.budgets.lateness_p99_ms=1000",
                 "--set", "tasks.main.budgets.overruns=1000",
                 "--junit", str(junit), "--report", str(report)])
    assert code == 1
    assert "result: FAIL" in capsys.readouterr().out
    cases = _junit(junit)
    assert set(cases) == {f"demo_standard_blocks.main.{k}" for k in
                          ("exec_max_ms", "exec_p99_ms", "lateness_p99_ms", "overruns")} | {
                          "demo_standard_blocks.slow.budgets", "demo_standard_blocks.plc.state"}
    failed = cases["demo_standard_blocks.main.exec_max_ms"]
    assert len(failed.result) == 1 and isinstance(failed.result[0], junitparser.Failure)
    msg = failed.result[0].message
    assert msg.startswith("exec max ") and msg.endswith(" ms > budget 0.000 ms")
    assert cases["demo_standard_blocks.main.exec_p99_ms"].is_passed
    assert cases["demo_standard_blocks.slow.budgets"].is_skipped
    xml = junitparser.JUnitXml.fromfile(str(junit))
    assert cases["demo_standard_blocks.plc.state"].is_passed
    assert (xml.tests, xml.failures) == (6, 1)
    data = json.loads(report.read_text())
    cc = data["check_cycle"]
    assert cc["pass"] is False and cc["warmup_cycles"] == 3
    # Warm-up cycles run but are not counted; the run stops after the counted ones.
    assert data["tasks"]["main"]["cycles"] == 23
    assert data["tasks"]["main"]["counted_cycles"] == 20
    assert cc["conditions"]["sched_fifo"] in ("true", "false")


def test_check_cycle_repeat_pass_and_plot(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    png, report = tmp_path / "cc.png", tmp_path / "cc.json"
    code = main(["check-cycle", DEMO, "--cycles", "10", "--repeat", "2", "--quiet",
                 "--set", "tasks.main.budgets={exec_max_ms: 1000, overruns: 1000}",
                 "--plot", str(png), "--report", str(report)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "spread over 2 runs" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cc = json.loads(report.read_text())["check_cycle"]
    assert len(cc["runs"]) == 2
    r = next(r for r in cc["results"] if r["task"] == "main" and r["budget"] == "exec_max_ms")
    assert len(r["values"]) == 2 and r["spread"]["max"] == r["measured"]


def test_a_run_that_leaves_run_fails_the_check(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    junit = tmp_path / "cc.xml"
    # autostart off: the PLC stays in STOP, so its blocks never run.
    code = main(["check-cycle", DEMO, "--cycles", "10", "--quiet", "--set", "plc.autostart=false",
                 "--junit", str(junit)])
    assert code == 1
    out = capsys.readouterr().out
    assert "plc state: run 1: the PLC ended in STOP, not RUN" in out
    assert "result: FAIL (" in out and "the PLC left RUN)" in out
    state = _junit(junit)["demo_standard_blocks.plc.state"]
    assert isinstance(state.result[0], junitparser.Failure)
    assert state.result[0].message == "run 1: the PLC ended in STOP, not RUN"


def test_junit_has_the_shape_pytest_writes(tmp_path: Path, pytester: pytest.Pytester) -> None:
    import xml.etree.ElementTree as ET

    from tools.compliance.junit_report import write_junit

    pytester.makepyfile(test_shape="def test_ok():\n    pass\n\ndef test_bad():\n"
                                   "    assert False, 'no'\n")
    theirs = tmp_path / "pytest.xml"
    pytester.runpytest(f"--junitxml={theirs}")
    ours = tmp_path / "ours.xml"
    run = {"main": _stats(2.0, 0.5, 0, exec_p99_ms=1.0, overruns=0)}
    write_junit(ours, evaluate([run]), "proj", 1.0, {"load": "none"})

    def shape(path: Path) -> dict[str, set[str]]:
        out: dict[str, set[str]] = {}
        for el in ET.parse(path).iter():
            out.setdefault(el.tag, set()).update(el.attrib)
        return out

    mine, pytests = shape(ours), shape(theirs)
    for tag in ("testsuites", "testsuite", "testcase", "failure", "properties", "property"):
        if tag in pytests:
            assert tag in mine, tag
            # Every attribute pytest writes on an element, ours writes too.
            assert pytests[tag] <= mine[tag], (tag, pytests[tag] - mine[tag])
    assert ET.parse(ours).getroot().tag == ET.parse(theirs).getroot().tag == "testsuites"


def test_check_cycle_serves_a_device_simulation(tmp_path: Path) -> None:
    # The generic-I/O demo: its device_simulation section (CiA 401 panel, Modbus
    # coupler) serves the devices, as for plc run, instead of a boot-up that never comes.
    # Relaxed device timeouts: the real clock on a shared host is not under test here.
    report = tmp_path / "conveyor.json"
    code = main(["check-cycle", CONVEYOR, "--cycles", "50", "--quiet",
                 "--report", str(report), "--set", "devices.coupler.timeout_ms=500",
                 "--set", "devices.coupler.stale_after_ms=2000",
                 "--set", "devices.panel.heartbeat_consumer_ms=1000"])
    data = json.loads(report.read_text())
    assert code == 0, data["faults"]
    assert data["plc_state"] == "RUN" and data["check_cycle"]["pass"] is True
    assert data["devices"]["panel"]["nodes"]["panel"]["node_state"] == "operational"
    assert data["devices"]["coupler"]["blocks"]["eyes"]["quality"] == "GOOD"
