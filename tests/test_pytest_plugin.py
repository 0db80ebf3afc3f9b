"""The pytest plugin: fixtures, helpers that pass and fail, options, the real-time marker."""

from __future__ import annotations

from pathlib import Path

import pytest

from tools import pytest_plugin
from tools.compliance.plc_result import PlcResult
from tools.compliance.project_run import RunOutcome, RunSpec

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "io_config" / "demo_standard_blocks.yaml"
CONVEYOR = ROOT / "io_config" / "conveyor_demo.yaml"


def _user_file(pytester: pytest.Pytester, body: str) -> None:
    pytester.makepyfile(test_user=f"import pytest\nPROJECT = {str(DEMO)!r}\n" + body)


def test_fixtures_and_helpers_pass_and_fail_as_they_should(pytester: pytest.Pytester) -> None:
    _user_file(pytester, '''
def test_values(plc_run):
    r = plc_run(PROJECT, cycles=60, record=["lamp"])
    r.assert_value("lamp", cycle=50, expected=True)
    r.assert_state("run")
    r.assert_no_faults()

def test_wrong_value(plc_run):
    plc_run(PROJECT, cycles=60, record=["lamp"]).assert_value("lamp", 10, True)

def test_budget_missed(plc_run):
    plc_run(PROJECT, cycles=20).assert_budgets("main", exec_max_ms=0.0)

def test_wrong_state(plc_run):
    plc_run(PROJECT, cycles=5).assert_state("error")

def test_load(plc_load):
    assert "lamp" in plc_load(PROJECT).variables

def test_bad_override(plc_run):
    plc_run(PROJECT, cycles=5, overrides=["tasks.main.interval_ms=ten"])
''')
    res = pytester.runpytest("-p", "tools.pytest_plugin")
    res.assert_outcomes(passed=2, failed=4)
    out = res.stdout.str()
    assert "lamp after cycle 10: False, expected True" in out
    assert "budget(s) missed: task main: exec max " in out
    assert "> budget 0.000 ms" in out
    assert "PLC state RUN, expected ERROR" in out
    assert "--set:1:1: tasks.main.interval_ms: expected a number" in out


def test_plc_set_option_reaches_every_run(pytester: pytest.Pytester) -> None:
    _user_file(pytester, '''
def test_fast_blinks(plc_run):
    assert plc_run(PROJECT, cycles=120, record=["blink_count"]).value("blink_count", -1) >= 5
''')
    pytester.runpytest("-p", "tools.pytest_plugin").assert_outcomes(failed=1)
    pytester.runpytest("-p", "tools.pytest_plugin", "--plc-set",
                       "variables.half_period.initial=0.1").assert_outcomes(passed=1)


def test_realtime_marker_skips_where_not_granted(pytester: pytest.Pytester,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    _user_file(pytester, '''
@pytest.mark.plc_realtime
def test_timing():
    pass
''')
    monkeypatch.setattr(pytest_plugin, "realtime_available",
                        lambda: (False, "SCHED_FIFO refused (test)"))
    res = pytester.runpytest("-p", "tools.pytest_plugin", "-rs")
    res.assert_outcomes(skipped=1)
    assert "real-time scheduling not available: SCHED_FIFO refused (test)" in res.stdout.str()
    monkeypatch.setattr(pytest_plugin, "realtime_available", lambda: (True, "granted"))
    pytester.runpytest("-p", "tools.pytest_plugin").assert_outcomes(passed=1)
    res = pytester.runpytest("-p", "tools.pytest_plugin", "--plc-skip-realtime", "-rs")
    res.assert_outcomes(skipped=1)


def test_realtime_probe_answers_with_a_reason() -> None:
    pytest_plugin.realtime_available.cache_clear()
    ok, why = pytest_plugin.realtime_available()
    assert isinstance(ok, bool) and why


def _result(faults: list[dict[str, object]]) -> PlcResult:
    report = {"plc_state": "ERROR", "faults": faults}
    stats = {"main": {"interval_ms": 10.0, "budgets": {}}}
    return PlcResult(RunSpec("x.yaml"), RunOutcome(report, stats, {"v": [1.0, 2.0]}))


def test_fault_helpers() -> None:
    fault = {"source": "adc", "code": "bad_inputs", "message": "no answer",
             "severity": "ERROR", "cycle": 12}
    r = _result([fault])
    assert r.assert_fault("bad_inputs", source="adc", cycle=12) == fault
    with pytest.raises(AssertionError, match="no fault 'bad_inputs' from drives"):
        r.assert_fault("bad_inputs", source="drives")
    with pytest.raises(AssertionError, match=r"1 fault.* ERROR or worse: adc: bad_inputs"):
        r.assert_no_faults("error")
    _result([{**fault, "severity": "WARNING"}]).assert_no_faults("error")
    r.assert_value("v", -1, 2.1, abs_tol=0.2)
    with pytest.raises(KeyError, match="was not recorded"):
        r.value("w", 0)
    with pytest.raises(IndexError, match="no cycle 5"):
        r.value("v", 5)
    with pytest.raises(KeyError, match="unknown budget"):
        r.assert_budgets("main", exec_p98_ms=1.0)


@pytest.mark.serial  # real-clock cycles: a loaded core skips some
def test_plc_clock_option_selects_the_real_clock(pytester: pytest.Pytester) -> None:
    _user_file(pytester, '''
def test_clock(plc_run):
    r = plc_run(PROJECT, cycles=10)
    assert r.report["virtual_time"] is False
    # The real clock measures lateness (the virtual one has none to measure); the
    # first cycle is warm-up, outside the statistics.
    assert r.stats("main")["lateness_ms"]["count"] == 9
    assert [b.spec.key for b in r.budget_results("main")][0] == "exec_p50_ms"
''')
    pytester.runpytest("-p", "tools.pytest_plugin", "--plc-clock", "real").assert_outcomes(
        passed=1)
    pytester.runpytest("-p", "tools.pytest_plugin").assert_outcomes(failed=1)


def test_plc_run_serves_a_device_simulation(pytester: pytest.Pytester) -> None:
    # The generic-I/O demo: plc_run starts its device_simulation section as plc run does.
    pytester.makepyfile(test_user=f'''
PROJECT = {str(CONVEYOR)!r}

def test_start_runs_the_belt(plc_run):
    r = plc_run(PROJECT, cycles=80, record=["coupler.motor"])
    r.assert_state("run")
    r.assert_no_faults("error")
    r.assert_value("coupler.motor", cycle=40, expected=False)
    r.assert_value("coupler.motor", cycle=79, expected=True)
''')
    pytester.runpytest("-p", "tools.pytest_plugin").assert_outcomes(passed=1)
