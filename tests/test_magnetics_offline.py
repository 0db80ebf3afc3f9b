"""Offline estimation of a READINGS CSV into a POSES CSV (``plc estimate``)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from runtime.errors import PlcError
from tools.commands.estimate_offline import POSES_HEADER, BadRowPolicy, ReadingsError, estimate_csv

NAMES = [f"hes{i:02d}" for i in range(25)]


def path_pose(k: int) -> Pose:
    a = 2.0 * math.pi * k / 200.0
    return Pose.from_angles([8.0 * math.cos(a), 8.0 * math.sin(a), 45.0], 15.0, 30.0)


def write_readings(path: Path, n: int, columns: list[str] | None = None) -> list[Pose]:
    rng = np.random.default_rng(4)
    meas = MeasurementModel(CylinderModel(), SensorArray.grid())
    columns = columns or ["t_s", *NAMES]
    truth = []
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for k in range(n):
            pose = path_pose(k)
            truth.append(pose)
            bz = meas.predict(pose) + rng.normal(0.0, 0.01, 25)
            values = {"t_s": k * 0.01, **dict(zip(NAMES, bz, strict=True)), "extra": 7}
            writer.writerow([f"{values[c]:.6f}" for c in columns])
    return truth


def read_poses(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_round_trip_with_shuffled_columns(tmp_path: Path) -> None:
    src, dst = tmp_path / "readings.csv", tmp_path / "poses.csv"
    columns = ["extra", *reversed(NAMES), "t_s"]
    truth = write_readings(src, 60, columns)
    calls: list[tuple[int, int]] = []
    summary = estimate_csv(src, dst, {"model": "cylinder"},
                           progress=lambda done, total: calls.append((done, total)))
    assert summary.rows == 60 and summary.ok == 60 and summary.cold_starts == 1
    assert calls[-1] == (60, 60)
    rows = read_poses(dst)
    with open(dst) as handle:
        assert handle.readline().strip().split(",") == list(POSES_HEADER)
    assert len(rows) == 60
    for row, pose in zip(rows, truth, strict=True):
        got = np.array([float(row[k]) for k in ("x_mm", "y_mm", "z_mm")])
        assert np.linalg.norm(got - pose.position_mm) < 1.0
        assert int(row["status"]) == 0
    assert float(rows[5]["t_s"]) == pytest.approx(0.05)


def test_bad_rows_are_reported_not_fatal(tmp_path: Path) -> None:
    src, dst = tmp_path / "readings.csv", tmp_path / "poses.csv"
    write_readings(src, 10)
    lines = src.read_text().splitlines()
    lines[3] = lines[3].rsplit(",", 1)[0]                  # one column short
    lines[5] = lines[5].replace(lines[5].split(",")[4], "abc", 1)  # not a number
    parts = lines[7].split(",")
    parts[2] = "nan"                                       # one NaN channel: still solved
    lines[7] = ",".join(parts)
    src.write_text("\n".join(lines) + "\n")
    summary = estimate_csv(src, dst)
    assert summary.rows == 10 and summary.bad_rows == 2
    assert summary.messages[0].startswith(f"{src}:4: expected 26 columns, found 25")
    assert f"{src}:6: not a number" in summary.messages[1]
    rows = read_poses(dst)
    assert len(rows) == 10
    assert rows[2]["status"] == "2" and rows[2]["x_mm"] == "nan"
    assert rows[6]["status"] == "0"
    with pytest.raises(ReadingsError, match=r":4: expected 26 columns"):
        estimate_csv(src, dst, on_bad_row=BadRowPolicy.RAISE)


def test_missing_columns_and_files_raise_plc_errors(tmp_path: Path) -> None:
    src = tmp_path / "readings.csv"
    src.write_text("t_s,hes00,hes01\n0,1,2\n")
    with pytest.raises(PlcError, match=r"readings.csv:1: missing columns hes02"):
        estimate_csv(src, tmp_path / "out.csv")
    with pytest.raises(ReadingsError, match="cannot read"):
        estimate_csv(tmp_path / "absent.csv", tmp_path / "out.csv")
    with pytest.raises(ReadingsError, match="unknown parameter"):
        estimate_csv(src, tmp_path / "out.csv", {"colour": "red"})


def test_two_thousand_samples(tmp_path: Path) -> None:
    # The 2000-sample budget (< 4 s) is measured in the report, not asserted here.
    src, dst = tmp_path / "readings.csv", tmp_path / "poses.csv"
    write_readings(src, 2000)
    summary = estimate_csv(src, dst)
    assert summary.rows == 2000 and summary.ok == 2000
