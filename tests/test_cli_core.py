"""The plc command on the standard-blocks demo: validate, run, report, trace, errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from tools.cli import main

ROOT = Path(__file__).resolve().parents[1]
DEMO = str(ROOT / "io_config" / "demo_standard_blocks.yaml")


def test_validate_ok(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", DEMO]) == 0
    assert "valid" in capsys.readouterr().out


def test_validate_errors_exit_2_one_line_each(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("tasks:\n  main: {interval_ms: ten}\nvariables:\n  x: {type: FOO}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"{bad}:2:10: tasks.main.interval_ms: expected a number, found 'ten' (a string)",
        f"{bad}:4:7: variables.x.type: expected one of BOOL, SINT, INT, DINT, LINT, USINT, "
        "UINT, UDINT, ULINT, BYTE, WORD, DWORD, REAL, LREAL, TIME, STRING, found 'FOO'",
    ]


def test_validate_with_set(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", DEMO, "--set", "tasks.main.interval_ms=0.5"]) == 2
    assert "--set:1:1: tasks.main.interval_ms: expected a multiple of the base tick" in (
        capsys.readouterr().err)


def test_run_virtual_demo_report_and_trace(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    report, trace = tmp_path / "r.json", tmp_path / "t.csv"
    rc = main(["run", DEMO, "--virtual-time", "--duration", "10", "--report", str(report),
               "--trace", str(trace), "--no-hmi", "--quiet"])
    assert rc == 0
    data = json.loads(report.read_text())
    for key in ("duration_s", "virtual_time", "cycles", "plc_state", "faults", "tasks"):
        assert key in data
    assert data["duration_s"] == 10.0 and data["virtual_time"] is True
    assert data["tasks"]["main"]["cycles"] == 1000
    assert data["tasks"]["slow"]["cycles"] == 100
    for key in ("interval_ms", "cycles", "exec_ms", "lateness_ms", "overruns"):
        assert key in data["tasks"]["main"]
    with trace.open() as f:
        rows = [r for r in csv.reader(f) if not r[0].startswith("#")]
    assert rows[0] == ["t_s", "cycle", "lamp", "lamp_off", "blink_count", "fan"]
    assert len(rows) == 1001  # header + one row per cycle, none lost
    lamp = [int(r[2]) for r in rows[1:]]
    assert 0 < sum(lamp) < 1000  # it blinks


def test_run_virtual_needs_duration(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", DEMO, "--virtual-time", "--no-hmi"]) == 2
    assert "--duration" in capsys.readouterr().err


def test_missing_config_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "/nonexistent.yaml"]) == 2
    assert "cannot read" in capsys.readouterr().err
