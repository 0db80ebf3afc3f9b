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


def test_baseline_is_the_same_with_the_devices_in_their_own_process(tmp_path: Path) -> None:
    """The magnet is taken away before the device process starts; same samples."""
    files = {}
    for devices in ("in_process", "processes"):
        files[devices] = tmp_path / f"{devices}.yaml"
        assert main(["baseline", str(CAPSULE), "--output", str(files[devices]), "--samples",
                     "20", "--set", f"simulation.devices={devices}"]) == 0
    inside, outside = (yaml.safe_load(f.read_text()) for f in files.values())
    assert inside["baseline_mT"] == outside["baseline_mT"]
    assert abs(sum(outside["baseline_mT"]) / 25 - (-0.045)) < 0.03  # no magnet in it
