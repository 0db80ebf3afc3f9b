"""Determinism as a test: same seed, same reports and traces on the virtual clock."""

from __future__ import annotations

from pathlib import Path

import pytest

from tools.cli import main
from tools.compliance.determinism import EXCLUDED, check_determinism, comparable
from tools.compliance.project_run import RunSpec, run_spec

ROOT = Path(__file__).resolve().parents[1]
CAPSULE = str(ROOT / "io_config" / "capsule_tracking.yaml")
DEMO = str(ROOT / "io_config" / "demo_standard_blocks.yaml")
CONVEYOR = str(ROOT / "io_config" / "conveyor_demo.yaml")


def test_comparable_drops_exactly_the_wall_clock_fields() -> None:
    report = {
        "wall_s": 1.0, "speedup": 3.0, "cycles": 10,
        "tasks": {"main": {"exec_ms": {"p99": 1.0}, "overruns": 2, "watchdog_trips": 1,
                           "lateness_ms": {"p99": 0.0}, "cycles": 10}},
        "devices": {"adc": {"endpoint": "tcp 127.0.0.1:4242",
                            "stats": {"reads": 10, "last_exchange_ms": 0.5}},
                    "drives": {"drives": {"w1": {"endpoint": "x", "state": "ON"}}}},
        "faults": [{"code": "watchdog", "message": "cycle 2.1 ms"},
                   {"code": "await_timeout", "message": "late"}],
    }
    out = comparable(report)
    assert out == {
        "cycles": 10,
        "tasks": {"main": {"lateness_ms": {"p99": 0.0}, "cycles": 10}},
        "devices": {"adc": {"stats": {"reads": 10}}, "drives": {"drives": {"w1": {"state": "ON"}}}},
        "faults": [{"code": "await_timeout", "message": "late"}],
    }
    assert report["wall_s"] == 1.0  # the input is left alone
    assert all(why for _, why in EXCLUDED)


def test_capsule_same_seed_identical_different_seed_not() -> None:
    res = check_determinism(CAPSULE, ["simulation.seed=3"], cycles=40)
    assert res.ok, res.report_diff[:20] + res.trace_diff[:20]
    assert res.trace_rows > 40
    # The check can fail: another seed changes the noise, hence estimates and trace.
    a = run_spec(RunSpec(CAPSULE, ("simulation.seed=3",), 40, record=("pose.x_mm",)))
    b = run_spec(RunSpec(CAPSULE, ("simulation.seed=4",), 40, record=("pose.x_mm",)))
    assert comparable(a.report) != comparable(b.report)
    assert a.values["pose.x_mm"] != b.values["pose.x_mm"]


def test_check_determinism_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-determinism", DEMO, "--cycles", "120", "--runs", "3"]) == 0
    assert "identical reports and identical traces" in capsys.readouterr().out
    assert main(["check-determinism", DEMO, "--runs", "1"]) == 2


def test_conveyor_demo_with_its_device_simulation(capsys: pytest.CaptureFixture[str]) -> None:
    # 150 cycles: the scripted operator's start at 0.5 s runs the belt in both runs.
    assert main(["check-determinism", CONVEYOR, "--cycles", "150"]) == 0
    assert "deterministic: 2 virtual-clock runs of 150 cycles" in capsys.readouterr().out
    outcome = run_spec(RunSpec(CONVEYOR, cycles=150, record=["coupler.motor"]))
    assert outcome.report["device_simulation"] == {"operator_steps": 2,
                                                   "plant": {"kind": "conveyor",
                                                             "delivered": 0}}
    assert outcome.values["coupler.motor"][40] is False
    assert outcome.values["coupler.motor"][-1] is True
