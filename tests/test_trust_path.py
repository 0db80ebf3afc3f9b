"""The bad paths as a user meets them, through ``plc run`` and the HMI.

A user's block that raises, a block that writes NaN to an output declared finite, an
operator's out-of-rule write, a malformed request body, and the stop signals of a
service manager. Each test runs the ``plc`` command as a subprocess (or the PLC as
``plc run`` builds it) and checks what the user sees: exit code, report, trace, HTTP
status. Waits are bounded waits for a state, never timing assertions.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import select
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from machine_rig import CAPSULE, DEMO, ROOT, free_tcp_port

from io_config.builder import build_plc
from runtime.clock import VirtualClock
from runtime.plc import PlcState
from tools.run.project_loading import load

PLC = [sys.executable, "-m", "tools.cli"]
START_S = 60.0
"""Bound on a ``plc run`` start (imports, simulators) on a loaded host."""

USER_BLOCK = '''
import math

from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class Boom(FunctionBlock):
    """Raises from cycle ``from_cycle`` on while ``armed``; writes NaN when asked."""

    x = Input[float](IecType.LREAL)
    y = Output[float](IecType.LREAL)
    from_cycle = Param[int](IecType.DINT, default=50)
    armed = Param[bool](IecType.BOOL, default=True)
    nan = Param[bool](IecType.BOOL, default=False)

    def call(self, ctx: CycleContext) -> None:
        if self.armed and ctx.cycle >= self.from_cycle:
            if self.nan:
                self.y = math.nan
                return
            raise RuntimeError(f"boom at cycle {ctx.cycle}")
        self.y = 2.0 * self.x


class Fragile(FunctionBlock):
    """Accepts any gain when checked, refuses it when applied while ``brittle``."""

    y = Output[float](IecType.LREAL)
    gain = Param[float](IecType.LREAL, default=1.0)
    brittle = False

    def on_param_changed(self, key: str) -> None:
        if Fragile.brittle:
            raise RuntimeError("the gain table is locked")

    def call(self, ctx: CycleContext) -> None:
        self.y = self.gain
'''

PROJECT = '''
project: {name: boom}
tasks:
  main: {interval_ms: 10, blocks: [b]}
variables:
  x: {type: LREAL, initial: 1.0}
  out: {type: LREAL, area: output, safe_value: -1.0, min: -10.0, max: 10.0}
blocks:
  b: {type: "boom_block:Boom", inputs: {x: x}, outputs: {y: out}, params: {PARAMS}}
'''


def _project(tmp_path: Path, params: str = "") -> Path:
    (tmp_path / "boom_block.py").write_text(USER_BLOCK)
    path = tmp_path / "boom.yaml"
    path.write_text(PROJECT.replace("PARAMS", params))
    return path


def _env(tmp_path: Path) -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(tmp_path)]))


def _trace_rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        rows = [r for r in csv.DictReader(f) if not r["t_s"].startswith("#")]
    return rows


@pytest.fixture
def user_block(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    sys.modules.pop("boom_block", None)


# -- a user's block that raises ------------------------------------------------------


def test_block_exception_through_plc_run_is_a_fault_with_safe_outputs(tmp_path: Path) -> None:
    config = _project(tmp_path)
    report, trace = tmp_path / "r.json", tmp_path / "t.csv"
    done = subprocess.run(
        [*PLC, "run", str(config), "--virtual-time", "--duration", "2", "--report",
         str(report), "--trace", str(trace), "--no-hmi", "--quiet"],
        cwd=tmp_path, env=_env(tmp_path), capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr  # the run ended in ERROR
    assert "Traceback" not in done.stderr
    data = json.loads(report.read_text())
    assert data["plc_state"] == "ERROR"
    [fault] = data["faults"]
    assert fault["source"] == "b" and fault["code"] == "block_exception"
    assert fault["severity"] == "ERROR" and fault["cycle"] == 50
    assert "RuntimeError: boom at cycle 50" in fault["message"]
    assert "boom_block.py" in fault["message"]  # where, in the user's file
    rows = _trace_rows(trace)
    assert len(rows) == data["cycles"]  # one row per cycle of the run
    values = {int(r["cycle"]): float(r["out"]) for r in rows}
    assert all(values[c] == 2.0 for c in range(50))  # the failed cycle published nothing
    assert all(v == -1.0 for c, v in values.items() if c > 50)  # then the safe value


def test_block_exception_recovers_with_ack_and_start(user_block: Path) -> None:
    project = load(str(_project(user_block)))
    plc = build_plc(project, VirtualClock())
    try:
        plc.run(1.0)
        assert plc.state is PlcState.ERROR
        assert plc.image["out"].value == -1.0
        block = next(iter(plc.blocks()))
        plc.write_variable("b.armed", False)  # the program is mended
        plc.command("ack")
        plc.run(0.05)
        assert plc.state is PlcState.STOP
        plc.command("start")
        plc.run(0.1)
        assert plc.state is PlcState.RUN
        assert plc.image["out"].value == 2.0
        assert block.__dict__["armed"] is False
    finally:
        plc.close()


def test_nan_to_an_output_declared_finite_is_a_fault(user_block: Path) -> None:
    project = load(str(_project(user_block, "nan: true, from_cycle: 10")))
    plc = build_plc(project, VirtualClock())
    try:
        plc.run(0.5)
        assert plc.state is PlcState.ERROR
        [fault] = plc.faults
        assert fault.code == "nonfinite_output" and fault.source == "b"
        assert "out" in fault.message and fault.cycle == 10
        assert plc.image["out"].value == -1.0  # NaN never reached the variable
    finally:
        plc.close()


def test_exception_while_applying_a_write_is_a_fault(user_block: Path) -> None:
    (user_block / "boom_block.py").write_text(USER_BLOCK)
    config = user_block / "fragile.yaml"
    config.write_text('''
project: {name: fragile}
tasks:
  main: {interval_ms: 10, blocks: [f]}
variables:
  y: {type: LREAL, area: output}
blocks:
  f: {type: "boom_block:Fragile", outputs: {y: y}}
''')
    plc = build_plc(load(str(config)), VirtualClock())
    import boom_block

    try:
        plc.run(0.05)
        plc.write_variable("f.gain", 3.0)  # checked on a copy: accepted
        boom_block.Fragile.brittle = True
        plc.run(0.05)
        assert plc.state is PlcState.ERROR
        assert [f.code for f in plc.faults] == ["write_exception"]
        assert "the gain table is locked" in plc.faults[0].message
    finally:
        boom_block.Fragile.brittle = False
        plc.close()


# -- stop signals ----------------------------------------------------------------------


def _wait_stderr(proc: subprocess.Popen[str], needle: str) -> str:
    """Read stderr lines until one holds ``needle`` (bounded)."""
    assert proc.stderr is not None
    seen = ""
    deadline = time.monotonic() + START_S
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], 0.5)
        if ready:
            line = proc.stderr.readline()
            seen += line
            if needle in line:
                return line
        if proc.poll() is not None:
            break
    proc.kill()
    pytest.fail(f"never saw {needle!r} on stderr: {seen}{proc.communicate()[1]}")


@contextlib.contextmanager
def running(tmp_path: Path, args: list[str], ready: str) -> Iterator[subprocess.Popen[str]]:
    """``plc ARGS`` as a subprocess, yielded once ``ready`` shows on stderr; killed and
    reaped on leaving if it has not ended."""
    proc = subprocess.Popen([*PLC, *args], cwd=ROOT, env=_env(tmp_path),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_stderr(proc, ready)
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _stop(proc: subprocess.Popen[str], *signals: signal.Signals) -> str:
    """Send ``signals`` and wait for the end; returns stderr."""
    for sig in signals:
        proc.send_signal(sig)
    return proc.communicate(timeout=START_S)[1]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT],
                         ids=lambda s: s.name)
def test_stop_signal_ends_a_real_time_run_like_ctrl_c(tmp_path: Path,
                                                     sig: signal.Signals) -> None:
    report, trace = tmp_path / "r.json", tmp_path / "t.csv"
    # The first progress line ("t=") says cycles are running.
    with running(tmp_path, ["run", str(DEMO), "--report", str(report), "--trace", str(trace),
                            "--no-hmi"], "t=") as proc:
        err = _stop(proc, sig)
    assert proc.returncode == 0, err
    assert f"{sig.name} received" in err and "Traceback" not in err
    data = json.loads(report.read_text())
    assert data["stopped_by"] == sig.name
    assert data["shutdown"]["safe_state_reached"] is True
    rows = _trace_rows(trace)
    main_cycles = data["tasks"]["main"]["cycles"]
    assert main_cycles > 0
    # One row per executed cycle of the run, none lost.
    assert [int(r["cycle"]) for r in rows] == list(range(main_cycles))


def test_sigterm_on_the_capsule_machine_quick_stops_and_disables_the_drives(
        tmp_path: Path) -> None:
    report, trace = tmp_path / "r.json", tmp_path / "t.csv"
    with running(tmp_path, ["run", str(CAPSULE), "--virtual-time", "--duration", "600",
                            "--report", str(report), "--trace", str(trace), "--no-hmi"],
                 "t=") as proc:
        err = _stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    data = json.loads(report.read_text())
    assert data["stopped_by"] == "SIGTERM" and data["plc_state"] == "RUN"
    assert data["shutdown"]["safe_state_reached"] is True
    drives = data["devices"]["drives"]["drives"]
    assert len(drives) == 4
    assert all(d["state"] in ("SWITCH_ON_DISABLED", "READY_TO_SWITCH_ON")
               for d in drives.values()), drives
    rows = _trace_rows(trace)
    assert [int(r["cycle"]) for r in rows] == list(range(data["tasks"]["capsule"]["cycles"]))


# -- operator writes through the HMI -------------------------------------------------------


def _post(url: str, body: bytes, token: str) -> tuple[int, Any]:
    req = urllib.request.Request(url, data=body, method="POST")
    req.add_header("Content-Type", "application/json")
    req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read().decode())
    except urllib.error.HTTPError as err:
        with err:
            return err.code, json.loads(err.read().decode())


def _get(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as resp:
        return json.loads(resp.read().decode())


OUT_OF_RULE = [
    ("lowpass.cutoff_hz", b'{"value": 100}', "Nyquist"),
    ("lowpass.kind", b'{"value": "chebyshev"}', "expected one of"),
    ("pose.model", b'{"value": "sphere"}', "expected one of"),
    ("axis.anchors_mm", b'{"value": [[0, 0], [0, 0], [0, 0], [0, 0]]}', "anchors_mm"),
    ("axis.max_speed_mm_s", b'{"value": 1e400}', "finite"),
    ("axis.max_speed_mm_s", b'{"value": ' + b"9" * 400 + b"}", "range"),
    ("tracker.deadband_mm", b'{"value": ' + b"[" * 5000 + b"]" * 5000 + b"}", "nested"),
    ("tracker.deadband_mm", b'{"value": "\xff\xfe"}', "UTF-8"),
]


def test_out_of_rule_writes_through_the_hmi_get_400_and_the_plc_runs(tmp_path: Path) -> None:
    port, token = free_tcp_port(), "trust-path-token"
    report = tmp_path / "r.json"
    base = f"http://127.0.0.1:{port}/api/"
    with running(tmp_path, ["run", str(CAPSULE), "--virtual-time", "--duration", "600",
                            "--hmi", f"127.0.0.1:{port}", "--hmi-token", token, "--report",
                            str(report)], "HMI at") as proc:
        for name, body, needle in OUT_OF_RULE:
            status, answer = _post(base + "variables/" + name, body, token)
            assert status == 400, (name, answer)
            assert needle in answer["error"], (name, answer)
        status, answer = _post(base + "variables/tracker.deadband_mm", b'{"value": 4.0}',
                               token)
        assert status == 200, answer
        cycles = _get(base + "status")["cycles"]
        deadline = time.monotonic() + START_S
        while _get(base + "status")["cycles"] <= cycles + 20:
            assert time.monotonic() < deadline, "the PLC stopped cycling"
            time.sleep(0.1)
        status = _get(base + "status")
        assert status["plc_state"] == "RUN", status["faults"]
        assert _get(base + "variables/tracker.deadband_mm")["tracker.deadband_mm"][
            "value"] == 4.0
        err = _stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert "internal error" not in err and "Traceback" not in err
    data = json.loads(report.read_text())
    assert not [f for f in data["faults"] if f["severity"] == "ERROR"], data["faults"]


ST_BLOCK = """\
FUNCTION_BLOCK FB_Div
VAR_INPUT d : INT; END_VAR
VAR_OUTPUT q : INT; END_VAR
VAR n : INT; END_VAR
n := n + 1;
q := 7;
IF n > 20 THEN
    q := 100 / d;
END_IF
END_FUNCTION_BLOCK
"""


def test_st_run_time_error_through_plc_run_is_a_fault_naming_the_st_line(
        tmp_path: Path) -> None:
    (tmp_path / "div.st").write_text(ST_BLOCK)
    config = tmp_path / "st.yaml"
    config.write_text('''
project: {name: st-div}
tasks:
  main: {interval_ms: 10, blocks: [div]}
variables:
  d: {type: INT, initial: 0}
  q: {type: INT, area: output, safe_value: -1}
blocks:
  div: {type: "st:div.st:FB_Div", inputs: {d: d}, outputs: {q: q}}
''')
    report, trace = tmp_path / "r.json", tmp_path / "t.csv"
    done = subprocess.run(
        [*PLC, "run", str(config), "--virtual-time", "--duration", "1", "--report",
         str(report), "--trace", str(trace), "--no-hmi", "--quiet"],
        cwd=tmp_path, env=_env(tmp_path), capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    data = json.loads(report.read_text())
    assert data["plc_state"] == "ERROR"
    [fault] = data["faults"]
    assert fault["source"] == "div" and fault["code"] == "block_exception"
    assert "div.st:8: division by zero" in fault["message"], fault
    values = [int(r["q"]) for r in _trace_rows(trace)]
    assert values[:20] == [7] * 20 and set(values[21:]) == {-1}


def test_the_same_stop_delivered_twice_is_one_stop(tmp_path: Path) -> None:
    # `timeout` (or a shell) forwards the SIGTERM it got itself: the PLC sees two at once.
    report = tmp_path / "r.json"
    with running(tmp_path, ["run", str(DEMO), "--report", str(report), "--no-hmi"],
                 "t=") as proc:
        err = _stop(proc, signal.SIGTERM, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert "interrupted" not in err
    assert json.loads(report.read_text())["stopped_by"] == "SIGTERM"


# -- a device that dies mid-run ------------------------------------------------------


def _device_process(parent: int) -> int:
    """Pid of the simulated-devices child of ``parent`` (``simulation.devices``)."""
    deadline = time.monotonic() + START_S
    while time.monotonic() < deadline:
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
                cmdline = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == parent and b"multiprocessing.spawn" in cmdline:
                return int(entry.name)
        time.sleep(0.1)
    pytest.fail("the simulated devices never started in their own process")


def test_devices_that_die_mid_run_are_faults_and_the_safe_state(tmp_path: Path) -> None:
    """The device process killed (a power cut of the drives and the ADC module) while
    `plc run` runs: every loss is a named fault, the PLC ends in ERROR with its report,
    and the operator sees no traceback."""
    report = tmp_path / "r.json"
    with running(tmp_path, ["run", str(CAPSULE), "--virtual-time", "--scenario", "intestine",
                            "--duration", "8", "--no-hmi", "--report", str(report),
                            "--set", "simulation.devices=processes"], "t=") as proc:
        os.kill(_device_process(proc.pid), signal.SIGKILL)
        out, err = proc.communicate(timeout=START_S)
    assert proc.returncode != 0 and "Traceback" not in err, err
    data = json.loads(report.read_text())
    assert data["plc_state"] == "ERROR"
    codes = {(f["source"], f["code"]) for f in data["faults"]}
    assert ("adc", "modbus_timeout") in codes, codes
    assert ("drives", "heartbeat_lost") in codes or ("drives", "pdo_timeout") in codes, codes
    # The scores cover the run before the truth stopped, and say so.
    lost = data["simulation_lost"]
    assert 0.0 < lost["time_s"] < 8.0 and "ended" in lost["reason"]
    assert "simulated devices lost at t=" in out
