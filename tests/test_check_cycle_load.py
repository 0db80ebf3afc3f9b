"""``plc check-cycle --load``: the options, the report of what ran, and the clean-up."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from runtime.errors import ConfigError
from tools.cli import main
from tools.compliance.background_load import (
    LoadKind,
    LoadRecord,
    LoadSpec,
    machine_load,
    parse_loads,
)
from tools.compliance.chromium import chromium_available

ROOT = Path(__file__).resolve().parents[1]
DEMO = str(ROOT / "io_config" / "demo_standard_blocks.yaml")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_parse_loads() -> None:
    assert parse_loads(["cpu:2", "io", "HMI"]) == [
        LoadSpec(LoadKind.CPU, 2), LoadSpec(LoadKind.IO), LoadSpec(LoadKind.HMI)]
    with pytest.raises(ConfigError) as err:
        parse_loads(["cpu", "gpu", "io:3", "cpu:0"])
    assert err.value.issues == [
        "--load:1:1: load: expected cpu:N with N in 1..64, found 'cpu'",
        "--load:1:1: load: expected cpu:N, io or hmi, found 'gpu'",
        "--load:1:1: load: io takes no count, found 'io:3'",
        "--load:1:1: load: expected cpu:N with N in 1..64, found 'cpu:0'",
    ]


def test_machine_load_starts_and_ends_its_processes() -> None:
    record = LoadRecord()
    with machine_load(parse_loads(["cpu:2", "io"]), record):
        assert record.processes == 3
        assert all(_alive(p) for p in record.pids)
    assert not any(_alive(p) for p in record.pids)
    assert record.describe() == "cpu:2 + io"
    assert "2 busy process(es) at normal priority" in record.notes


def test_check_cycle_reports_the_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    report, junit = tmp_path / "r.json", tmp_path / "j.xml"
    main(["check-cycle", DEMO, "--cycles", "20", "--quiet", "--load", "cpu:1",
          "--report", str(report), "--junit", str(junit)])
    out = capsys.readouterr().out
    assert "load: cpu:1" in out and "realtime: SCHED_FIFO" in out
    cc = json.loads(report.read_text())["check_cycle"]
    assert cc["load"]["loads"] == ["cpu:1"]
    assert cc["conditions"]["load"] == "cpu:1"
    assert '<property name="load" value="cpu:1"' in junit.read_text()
    assert main(["check-cycle", DEMO, "--load", "disk"]) == 2


@pytest.mark.skipif(not chromium_available(), reason="needs Debian's Chromium and playwright")
def test_check_cycle_with_the_hmi_in_chromium(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    report = tmp_path / "r.json"
    main(["check-cycle", DEMO, "--cycles", "30", "--quiet", "--load", "hmi",
          "--report", str(report)])
    notes = json.loads(report.read_text())["check_cycle"]["load"]["notes"]
    assert any(n.startswith("HMI in headless Chromium: ") for n in notes), notes
