"""`plc baseline`: capture without the magnet, save, and use the file in a project."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from io_config.project import load_project
from tools.cli import main

CAPSULE = Path(__file__).resolve().parents[1] / "io_config" / "capsule_tracking.yaml"


def test_baseline_capture_and_use(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "baseline.yaml"
    assert main(["baseline", str(CAPSULE), "--output", str(out), "--samples", "20"]) == 0
    data = yaml.safe_load(out.read_text())
    assert data["kind"] == "hall_baseline" and data["channels"] == 25
    values = data["baseline_mT"]
    # Magnet away: what is left is the Earth field plus the sensor offsets.
    assert all(abs(v) < 0.2 for v in values)
    assert abs(sum(values) / len(values) - (-0.045)) < 0.03
    project = load_project(CAPSULE, [f"blocks.adc_field.params_file={out}"])
    assert project.blocks["adc_field"].params["baseline_mT"] == pytest.approx(values)
    assert "params_file" in capsys.readouterr().out
