"""The ``plc`` command on the whole machine: validate every shipped project, run the main
job on the virtual clock with report, trace and plot, clean errors, the offline
estimator on a recording, and the simulators as their own processes."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from machine_rig import (
    CAPSULE,
    CAPSULE_MODBUS,
    CHANNELS,
    CONFIG_DIR,
    ROOT,
    SHIPPED,
    free_tcp_port,
)
from pymodbus.client import ModbusTcpClient

from tools.cli import main
from tools.twin.recording import write_scenario_recording

PLC = [sys.executable, "-m", "tools.cli"]
"""The ``plc`` command as a subprocess, with this interpreter."""

SUBPROCESS_START_S = 30.0
"""Bound on a simulator process's start (imports, project load) on a loaded host."""


PROJECTS = sorted(CONFIG_DIR.glob("*.yaml"))
"""Every project shipped in io_config/ (register maps live in a subfolder)."""


def test_the_named_projects_are_shipped() -> None:
    assert set(SHIPPED) <= set(PROJECTS)


@pytest.mark.parametrize("config", PROJECTS, ids=lambda p: p.stem)
def test_validate_every_shipped_project(config: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(config)]) == 0
    out, err = capsys.readouterr()
    assert f"{config}: valid" in out
    assert err == ""


def test_run_capsule_virtual_writes_report_trace_and_plot(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    report_path, trace_path, plot_path = (tmp_path / "r.json", tmp_path / "t.csv",
                                          tmp_path / "p.png")
    code = main(["run", str(CAPSULE), "--virtual-time", "--duration", "2", "--scenario", "static",
                 "--no-hmi",
                 "--quiet", "--report", str(report_path), "--trace", str(trace_path),
                 "--plot", str(plot_path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "Traceback" not in out + err

    report = json.loads(report_path.read_text())
    assert report["duration_s"] == pytest.approx(2.0)
    assert report["virtual_time"] is True
    assert report["cycles"] == 200
    assert report["plc_state"] == "RUN"
    assert isinstance(report["faults"], list)
    assert not [f for f in report["faults"] if f["severity"] == "ERROR"], report["faults"]
    task = report["tasks"]["capsule"]
    assert task["interval_ms"] == 10.0
    assert task["cycles"] == 200
    for key in ("exec_ms", "lateness_ms"):
        assert {"p50", "p99", "max"} <= set(task[key]), task[key]
        assert all(math.isfinite(task[key][k]) for k in ("p50", "p99", "max"))
    assert isinstance(task["overruns"], int)
    loc = report["localization"]
    assert set(loc["rmse_mm"]) >= {"x", "y", "z"}
    assert set(loc["rmse_deg"]) >= {"theta", "phi"}
    assert "axis_rmse_deg" in loc
    assert all(loc["rmse_mm"][k] < 0.5 for k in "xyz"), loc["rmse_mm"]
    assert set(report["tracking"]["rmse_mm"]) >= {"x", "y"}
    assert isinstance(report["paper"], dict)

    with trace_path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    data = [r for r in rows[1:] if r and not r[0].startswith("#")]
    assert len(data) == 200  # one row per cycle
    assert [int(r[header.index("cycle")]) for r in data] == list(range(200))
    for name in ("t_s", "sim.true_x_mm", "tracking.magnet_x_mm", "pose.x_mm", "pose.z_mm",
                 "pose.theta_deg", "axis.ee_x_mm", "axis.cable_length_mm[0]",
                 "axis.cable_length_mm[3]", "drives.winch1.position_actual",
                 "drives.winch4.position_actual"):
        assert name in header, (name, header)
    assert all(len(r) == len(header) for r in data)
    z = np.array([float(r[header.index("pose.z_mm")]) for r in data[100:]])
    assert np.all(np.abs(z - 40.0) < 1.0)

    assert plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_unknown_scenario_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(CAPSULE), "--virtual-time", "--duration", "1", "--no-hmi",
                 "--quiet", "--scenario", "bogus"])
    out, err = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in out + err
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("--scenario:1:1: scenario:") for line in lines), err
    assert "bogus" in err


def test_run_bad_set_value_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(CAPSULE), "--virtual-time", "--duration", "1", "--no-hmi",
                 "--quiet", "--set", "devices.adc.port=notanumber"])
    out, err = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in out + err
    assert any(line.startswith("--set:1:1") and "devices.adc.port" in line
               for line in err.splitlines()), err


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_estimate_offline_on_a_recording(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    readings, truth, poses = tmp_path / "readings.csv", tmp_path / "truth.csv", tmp_path / "p.csv"
    write_scenario_recording("helical", readings, truth, duration_s=1.5, seed=3)
    _, rows_in = _read_csv(readings)
    assert len(rows_in) == 151
    code = main(["estimate", str(CAPSULE), "--input", str(readings), "--output", str(poses)])
    out, err = capsys.readouterr()
    assert code == 0, out + err
    header, rows = _read_csv(poses)
    assert header[:6] == ["t_s", "x_mm", "y_mm", "z_mm", "theta_deg", "phi_deg"]
    assert len(rows) == len(rows_in)
    assert [float(r[0]) for r in rows] == pytest.approx([float(r[0]) for r in rows_in])
    t_header, t_rows = _read_csv(truth)
    est = np.array([[float(r[header.index(k)]) for k in ("x_mm", "y_mm", "z_mm")]
                    for r in rows])
    true = np.array([[float(r[t_header.index(k)]) for k in ("x_mm", "y_mm", "z_mm")]
                     for r in t_rows])
    # The first sample is a cold start; after it the estimate follows the helix.
    err_mm = np.sqrt(np.mean((est[5:] - true[5:]) ** 2, axis=0))
    assert np.all(err_mm < 1.0), err_mm


def test_estimate_reports_a_garbage_row_without_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    readings, truth, poses = tmp_path / "readings.csv", tmp_path / "truth.csv", tmp_path / "p.csv"
    write_scenario_recording("static", readings, truth, duration_s=0.3)
    lines = readings.read_text().splitlines()
    n_rows = len(lines) - 1
    lines.insert(4, "0.025," + ",".join(["garbage"] * CHANNELS))  # file line 5
    readings.write_text("\n".join(lines) + "\n")
    code = main(["estimate", str(CAPSULE), "--input", str(readings), "--output", str(poses)])
    out, err = capsys.readouterr()
    assert code == 1  # some row was bad; the rest were estimated
    assert "Traceback" not in out + err
    assert f"{readings}:5:" in err, err
    assert "1 bad rows" in out
    _, rows = _read_csv(poses)
    assert len(rows) == n_rows + 1  # still one POSES row per input row
    assert rows[3][1] == "nan"
    assert all(r[1] != "nan" for i, r in enumerate(rows) if i != 3)


def _start(args: list[str]) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen([*PLC, *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _connect(port: int, proc: subprocess.Popen[str]) -> Any:
    """A client connected to the simulator once it listens (or a failed test)."""
    deadline = time.monotonic() + SUBPROCESS_START_S
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        client: Any = ModbusTcpClient("127.0.0.1", port=port, timeout=1.0)
        if client.connect():
            return client
        client.close()
        time.sleep(0.1)
    pytest.fail(f"the simulator never listened on port {port}")


def _finish(proc: subprocess.Popen[str]) -> tuple[int, str]:
    """Wait for the process to end by itself (--duration); kill it if it does not."""
    try:
        _, err = proc.communicate(timeout=SUBPROCESS_START_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("the simulator did not stop after --duration")
    return proc.returncode, err


@pytest.mark.parametrize("project", ["capsule_tracking.yaml", "capsule_tracking_hw.yaml"])
def test_sim_adc_process_serves_the_hall_registers(project: str) -> None:
    # The hardware project has no simulation section: the simulator still serves the
    # field of the default magnet, for commissioning a master against it.
    port = free_tcp_port()
    proc = _start(["sim", "adc", str(CAPSULE.with_name(project)), "--port", str(port),
                   "--duration", "2"])
    try:
        client = _connect(port, proc)
        try:
            rr = client.read_input_registers(0, count=CHANNELS, device_id=1)
            assert not rr.isError(), rr
            counts = np.array(rr.registers, dtype=np.uint16).view(np.int16)
        finally:
            client.close()
        assert counts.shape == (CHANNELS,)
        # The static magnet 40 mm above the centre: the centre sensor sees most field.
        assert int(np.argmax(counts)) == 12
        assert counts[12] > counts[0] > 0
    finally:
        code, err = _finish(proc)
    assert code == 0, err
    assert "Traceback" not in err


def test_sim_modbus_drives_process_serves_cia402_registers() -> None:
    port = free_tcp_port()
    proc = _start(["sim", "drives", str(CAPSULE_MODBUS), "--bus", "modbus", "--port",
                   str(port), "--duration", "2"])
    try:
        client = _connect(port, proc)
        try:
            for device_id in (1, 2, 3, 4):
                rr = client.read_holding_registers(10, count=5, device_id=device_id)
                assert not rr.isError(), (device_id, rr)
                statusword = rr.registers[0]
                assert statusword & 0x4F == 0x40, hex(statusword)  # switch on disabled
        finally:
            client.close()
    finally:
        code, err = _finish(proc)
    assert code == 0, err
    assert "Traceback" not in err


def test_sim_canopen_drives_process_starts_and_ends() -> None:
    proc = _start(["sim", "drives", str(CAPSULE), "--duration", "1"])
    code, err = _finish(proc)
    assert code == 0, err
    assert "4 CiA 402 drives" in err
    assert "Traceback" not in err
