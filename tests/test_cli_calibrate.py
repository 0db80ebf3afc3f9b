"""`plc calibrate` offline (CAL.csv -> CAL.yaml), its errors, and `plc estimate --calibration`.

Recordings come from the twin (magpylib field, robot errors) with gains of +-2 % and
a magnet pose drawn from a seed (the ``resting`` scenario), not chosen by hand.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import yaml

from function_blocks.acquisition.calibration import parse_calibration
from function_blocks.cdpr.geometry import CdprGeometry
from io_config.project import load_project
from tools.calibration.recording_csv import write_calibration_csv
from tools.cli import main
from tools.twin.calibration_recording import CalibrationRecording, record_calibration_pattern
from tools.twin.error_model import ErrorModel
from tools.twin.recording import record_scenario, write_readings_csv
from tools.twin.scenarios import build_scenario

CAPSULE = Path(__file__).resolve().parents[1] / "io_config" / "capsule_tracking.yaml"
NAMES = tuple(f"hes{i:02d}" for i in range(25))


def _record(tmp_path: Path, seed: int, gain_pct: float = 2.0,
            **options: object) -> tuple[Path, CalibrationRecording]:
    plan = build_scenario("resting", seed=seed)
    rec = record_calibration_pattern(
        plan, error_model=ErrorModel.standard(hall_gain_rel=gain_pct / 100.0), seed=seed,
        **options)  # type: ignore[arg-type]
    path = tmp_path / "cal.csv"
    write_calibration_csv(path, rec.t_s, rec.ee_xy_mm, rec.readings_mT, NAMES)
    return path, rec


def _calibrate(tmp_path: Path, seed: int) -> Path:
    """``plc calibrate`` of a pattern recorded without a baseline: its CAL.yaml."""
    path, _ = _record(tmp_path, seed=seed, baseline_samples=0)
    cal_yaml = tmp_path / "cal.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output",
                 str(cal_yaml)]) == 0
    return cal_yaml


def test_offline_calibration_recovers_the_gains(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    # The magnet of this seed does not sit under the home position: centre on it.
    path, rec = _record(tmp_path, seed=5)
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output", str(out),
                 "--plot", str(tmp_path / "cal.png")]) == 0
    text = capsys.readouterr().out
    assert "36 positions" in text and "params_file" in text
    data = yaml.safe_load(out.read_text())
    cal = parse_calibration(data, 25)
    # The block's correction undoes the sensors' gains to within 0.05 % rms.
    assert np.sqrt(np.mean((cal.gain * rec.true_gain - 1.0) ** 2)) < 0.0005
    assert cal.created_utc.endswith("Z") and cal.project == "capsule-tracking"
    assert cal.fit is not None and cal.fit["positions"] == 36
    assert len(cal.fit["sensor_gain_sigma"]) == 25 and cal.fit["flagged"] == {}
    assert (tmp_path / "cal.png").stat().st_size > 10_000
    # It is a params_file of the acquisition block, alone or after a baseline file.
    base = tmp_path / "baseline.yaml"
    base.write_text(yaml.safe_dump({"kind": "hall_baseline", "channels": 25,
                                    "baseline_mT": 0.01}))
    project = load_project(CAPSULE, [f"blocks.adc_field.params_file=[{base}, {out}]"])
    params = project.blocks["adc_field"].params
    assert params["gain"] == pytest.approx(cal.gain.tolist())
    assert params["baseline_mT"] == pytest.approx([0.01] * 25)
    assert params["calibration_source"] == "cal.yaml"
    assert params["calibration_created_utc"] == cal.created_utc


def test_estimate_with_calibration_removes_the_gain_errors(tmp_path: Path) -> None:
    seed = 8
    em = ErrorModel.standard(hall_gain_rel=0.02)
    cal_yaml = _calibrate(tmp_path, seed)
    # A static magnet seen by the same sensors (same seed: same gains and offsets);
    # the offsets are left in the readings: the calibration removes them too.
    readings = record_scenario("static", error_model=em, seed=seed, duration_s=1.0,
                               baseline_samples=0)
    rpath = tmp_path / "readings.csv"
    write_readings_csv(rpath, readings.t_s, readings.readings_mT)
    errors = {}
    for label, extra in (("raw", []), ("calibrated", ["--calibration", str(cal_yaml)])):
        poses = tmp_path / f"poses_{label}.csv"
        main(["estimate", str(CAPSULE), "--input", str(rpath), "--output", str(poses), *extra])
        with open(poses, newline="") as fh:
            rows = list(csv.DictReader(fh))
        est = np.array([[float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"])] for r in rows])
        # The bias (mean error over the samples): what the gains cause; the noise
        # of a single sample at 40 mm is larger and the same either way.
        errors[label] = float(np.linalg.norm(np.mean(est - readings.magnet_array_mm, axis=0)))
    assert errors["calibrated"] < 0.05
    assert errors["calibrated"] < errors["raw"] / 4.0


def test_estimate_with_calibration_reaches_the_cramer_rao_bound(tmp_path: Path) -> None:
    """Gains +-2 %, offsets +-0.05 mT left in both recordings, magnet pose from a seed."""
    from function_blocks.magnetics.cramer_rao import cramer_rao_bound
    from function_blocks.magnetics.cylinder import CylinderModel
    from function_blocks.magnetics.pose import Pose
    from function_blocks.magnetics.sensor_array import SensorArray

    seed = 11
    em = ErrorModel.standard(hall_gain_rel=0.02)
    cal_yaml = _calibrate(tmp_path, seed)
    helical = record_scenario("helical", error_model=em, seed=seed, duration_s=10.0,
                              baseline_samples=0)
    rpath = tmp_path / "helical.csv"
    write_readings_csv(rpath, helical.t_s, helical.readings_mT)
    poses = tmp_path / "poses.csv"
    assert main(["estimate", str(CAPSULE), "--input", str(rpath), "--output", str(poses),
                 "--calibration", str(cal_yaml)]) == 0
    with open(poses, newline="") as fh:
        rows = list(csv.DictReader(fh))
    est = np.array([[float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"])] for r in rows])
    rmse = np.sqrt(np.mean((est - helical.magnet_array_mm) ** 2, axis=0))
    bounds = np.array([cramer_rao_bound(CylinderModel(), SensorArray.grid(),
                                        Pose.from_angles(list(p), a[0], a[1]), 0.010)[:3]
                       for p, a in zip(helical.magnet_array_mm[::20],
                                       helical.angles_deg[::20], strict=True)])
    crb = np.sqrt(np.mean(bounds**2, axis=0))
    assert np.all(rmse / crb <= 1.3), rmse / crb


def test_csv_problems_are_file_line_errors(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path, _ = _record(tmp_path, seed=6, points_per_side=3)
    lines = path.read_text().splitlines()
    cells = lines[2].split(",")
    cells[7] = "oops"
    lines[2] = ",".join(cells)
    lines[4] = lines[4].rsplit(",", 1)[0]
    path.write_text("\n".join(lines) + "\n")
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output",
                 str(tmp_path / "c.yaml")]) == 2
    err = capsys.readouterr().err
    assert f"{path}:3: hes04: expected a number, found 'oops'" in err
    assert f"{path}:5: expected 28 columns, found 27" in err
    assert "Traceback" not in err
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,ee_x_mm,hes00\n0,1,2\n")
    assert main(["calibrate", str(CAPSULE), "--input", str(bad), "--output",
                 str(tmp_path / "c.yaml")]) == 2
    assert f"{bad}:1: missing columns ee_y_mm, hes01" in capsys.readouterr().err


def test_bad_recordings_give_a_clear_error(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path, _ = _record(tmp_path, seed=7, points_per_side=2)
    out = tmp_path / "c.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output", str(out)]) == 1
    assert "4 array positions, need at least 9" in capsys.readouterr().err
    far = CdprGeometry.square_frame().home_xy_mm + np.array([200.0, 0.0])
    path, _ = _record(tmp_path, seed=7, centre_xy_mm=tuple(far))
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output", str(out)]) == 1
    assert "out of the array's reach" in capsys.readouterr().err
    assert not out.exists()


def test_dead_channel_is_flagged_in_the_file(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    path, rec = _record(tmp_path, seed=9)
    readings = rec.readings_mT.copy()
    readings[:, 11] = 0.0
    write_calibration_csv(path, rec.t_s, rec.ee_xy_mm, readings, NAMES)
    out = tmp_path / "c.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output", str(out)]) == 0
    assert "warning: channel hes11 is dead" in capsys.readouterr().out
    data = yaml.safe_load(out.read_text())
    assert data["fit"]["flagged"] == {"hes11": "dead"}
    assert data["gain"][11] == 1.0


def test_estimate_refuses_a_bad_calibration_file(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    readings = record_scenario("static", seed=1, duration_s=0.1)
    rpath = tmp_path / "readings.csv"
    write_readings_csv(rpath, readings.t_s, readings.readings_mT)
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: hall_calibration\nchannels: 25\ngain: [1.0, 1.0]\n"
                   "offset_mT: 0.0\ncolour: red\n")
    assert main(["estimate", str(CAPSULE), "--input", str(rpath), "--output",
                 str(tmp_path / "p.csv"), "--calibration", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:3:1: gain: expected 25 values, found 2" in err
    assert f"{bad}:5:1: colour: unknown key" in err


def test_mean_gain_scale_from_the_command_line(tmp_path: Path) -> None:
    path, rec = _record(tmp_path, seed=10)
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(CAPSULE), "--input", str(path), "--output", str(out),
                 "--scale", "mean-gain"]) == 0
    data = yaml.safe_load(out.read_text())
    fit = data["fit"]
    assert fit["scale_constraint"] == "mean-gain"
    assert np.mean(fit["sensor_gain"]) == pytest.approx(1.0, abs=1e-6)
    assert fit["moment_scale"] == pytest.approx(float(np.mean(rec.true_gain)), abs=5e-4)
    truth = rec.true_gain / rec.true_gain.mean()
    assert np.sqrt(np.mean((np.array(fit["sensor_gain"]) - truth) ** 2)) < 0.0005
