"""`plc calibrate` live on the simulated machine (virtual clock): the sequence block moves
the array through the pattern, the fit finds the twin's gains, and `plc run` applies the
file, or not with `calibration_enabled=false`."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from machine_rig import CAPSULE

from function_blocks.acquisition.adc import AdcToField
from function_blocks.acquisition.calibration import parse_calibration
from io_config.builder import make_clock
from tools.calibration.output import stamp_calibration_ages
from tools.calibration.procedure import TARGET_X, TARGET_Y, add_calibration_sequence
from tools.cli import main
from tools.run.project_loading import load
from tools.simulation.machine import SimulatedMachine
from tools.simulation.project_simulation import running_plc
from tools.twin.error_model import ErrorModel


# Wall time is the simulated machine's (virtual clock): allow for a loaded host.
@pytest.mark.timeout(300)
def test_live_pattern_finds_the_twin_gains(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A 4 x 4 grid (the default is 6 x 6, 45 s of machine time, gains 0.008 % rms:
    # README) keeps the suite short and still finds the gains to 0.03 % rms.
    out, record = tmp_path / "cal.yaml", tmp_path / "cal.csv"
    assert main(["calibrate", str(CAPSULE), "--output", str(out), "--record", str(record),
                 "--quiet", "--points", "4", "--set", "simulation.seed=3"]) == 0
    text = capsys.readouterr().out
    match = re.search(r"pattern: 16 positions, ([0-9.]+) s of machine time", text)
    assert match is not None and float(match.group(1)) <= 30.0
    cal = parse_calibration(yaml.safe_load(out.read_text()), 25)
    truth = ErrorModel.standard().draw(3, 25).hall_gain
    assert np.sqrt(np.mean((cal.gain * truth - 1.0) ** 2)) < 0.0005
    assert cal.fit is not None and cal.fit["flagged"] == {}
    assert "twin truth: gains rms error" in text
    # The recorded samples fit offline to the same calibration.
    again = tmp_path / "again.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(record), "--output",
                 str(again)]) == 0
    cal2 = parse_calibration(yaml.safe_load(again.read_text()), 25)
    assert np.allclose(cal2.gain, cal.gain, atol=1e-6)


@pytest.mark.timeout(300)
def test_run_applies_the_calibration_and_set_disables_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(CAPSULE), "--output", str(out), "--quiet",
                 "--points", "4", "--dwell", "0.5"]) == 0
    capsys.readouterr()
    errors = {}
    for enabled in ("true", "false"):
        report = tmp_path / f"r_{enabled}.json"
        assert main(["run", str(CAPSULE), "--virtual-time", "--scenario", "static",
                     "--duration", "4", "--no-hmi", "--report", str(report),
                     "--set", f"blocks.adc_field.params_file={out}",
                     "--set", f"blocks.adc_field.params.calibration_enabled={enabled}"]) == 0
        err = capsys.readouterr().err
        expected = "Hall calibration cal.yaml, made" if enabled == "true" else \
            "Hall calibration off"
        assert expected in err
        rmse = json.loads(report.read_text())["localization"]["rmse_mm"]
        errors[enabled] = float(np.hypot(rmse["x"], rmse["y"]))
    # Standard error model, seed 1: the gains are what limits the uncalibrated run.
    assert errors["true"] < 0.1 < errors["false"]


def test_block_reports_the_calibration_in_use(tmp_path: Path) -> None:
    cal = tmp_path / "cal.yaml"
    cal.write_text(yaml.safe_dump({"kind": "hall_calibration", "channels": 25,
                                   "created_utc": "2026-01-02T03:04:05Z",
                                   "gain": [1.001] * 25, "offset_mT": 0.0}))
    project = load(str(CAPSULE), [f"blocks.adc_field.params_file={cal}"])
    stamp_calibration_ages(project)
    machine = SimulatedMachine.from_project(project, "static", make_clock(project, True))
    with running_plc(project, make_clock(project, True) if machine is None else machine.clock,
                     machine) as plc:
        plc.run(0.05)
        adc = next(b for b in plc.blocks() if isinstance(b, AdcToField))
        assert plc.image["sensors.calibrated"].value is True
        assert plc.image["sensors.calibration"].value == "cal.yaml, made 2026-01-02T03:04:05Z"
        age = plc.image["sensors.calibration_age_s"].value
        assert age >= 0.0
        plc.run(0.5)
        # The age goes on with the PLC clock from the file's age at start.
        assert plc.image["sensors.calibration_age_s"].value == pytest.approx(age + 0.5,
                                                                            abs=0.02)
        plc.write_variable("adc_field.calibration_enabled", False)
        plc.run(0.05)
        assert plc.image["sensors.calibration"].value == "off"
        assert plc.image["sensors.calibrated"].value is False
        assert plc.image["sensors.calibration_age_s"].value == -1.0
        gain, _ = adc.effective_calibration()
        assert np.all(gain == 1.0)


def test_adding_the_sequence_leaves_the_loaded_project_as_written() -> None:
    project = load(str(CAPSULE), [])
    calibrated, wiring = add_calibration_sequence(project, {"points_per_side": 4})
    assert wiring.sequence_block in calibrated.blocks
    order = calibrated.tasks[calibrated.blocks[wiring.axis_block].task].blocks
    assert order.index(wiring.sequence_block) == order.index(wiring.axis_block) - 1
    assert calibrated.blocks[wiring.adc_block].params["calibration_enabled"] is False
    # The project as loaded: no sequence, no targets, the axis still on the tracker.
    assert wiring.sequence_block not in project.blocks
    assert TARGET_X not in project.variables and TARGET_Y not in project.variables
    assert wiring.sequence_block not in project.tasks[project.blocks[wiring.axis_block].task].blocks
    assert project.blocks[wiring.axis_block].inputs["target_x_mm"].names != (TARGET_X,)
    assert "calibration_enabled" not in project.blocks[wiring.adc_block].params
