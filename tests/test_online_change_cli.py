"""``plc online-change`` end to end: ``plc run`` of a small project on the real clock
with its HMI, an ST file edited, the command run, the counter continued from its value;
the dry run, a refusal (exit 2), a missing token (exit 2), no PLC (exit 1); the run
report lists the changes. Waits are bounded waits for a state, never timings."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
import urllib.request
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from online_change_rig import write_files

from tools.cli import main

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "online-change-test-token"
WAIT_S = 30.0


@dataclass
class RunningPlc:
    folder: Path
    module: str
    process: subprocess.Popen[str]
    url: str = ""
    stderr: list[str] = field(default_factory=list)

    @property
    def config(self) -> Path:
        return self.folder / "project.yaml"

    def get(self, path: str) -> Any:
        with urllib.request.urlopen(self.url + path, timeout=10) as response:
            return json.loads(response.read().decode())

    def count(self) -> int:
        # None until the PLC's first snapshot reaches the HMI (slow on a loaded machine).
        return int(self.get("api/variables/count")["count"]["value"] or 0)


def _wait(what: str, check: Any, timeout_s: float = WAIT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture
def running(tmp_path: Path) -> Iterator[RunningPlc]:
    module = f"oc_gain_{uuid.uuid4().hex[:8]}"
    write_files(tmp_path, module)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)]),
           "PLC_HMI_TOKEN": TOKEN}
    process = subprocess.Popen(
        [sys.executable, "-m", "tools.cli", "run", str(tmp_path / "project.yaml"),
         "--hmi", "127.0.0.1:0", "--quiet", "--report", str(tmp_path / "report.json")],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rig = RunningPlc(tmp_path, module, process)

    def read() -> None:
        assert process.stderr is not None
        for line in process.stderr:
            rig.stderr.append(line)

    reader = threading.Thread(target=read, name="plc-run-stderr")
    reader.start()
    try:
        _wait("the HMI's address", lambda: any("HMI at" in s for s in rig.stderr))
        found = re.search(r"HMI at (\S+?)#token=", "".join(rig.stderr))
        assert found, rig.stderr
        rig.url = found.group(1)
        _wait("the counter counting", lambda: rig.count() > 20)
        yield rig
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
        try:
            process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)
        reader.join(10)
        if process.stdout is not None:
            process.stdout.close()


def test_online_change_of_a_running_plc(running: RunningPlc,
                                        capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    write_files(running.folder, running.module, step=3)
    assert main(["online-change", str(running.config), "--url", running.url, "--dry-run",
                 "--token", TOKEN]) == 0
    out = capsys.readouterr().out
    assert "dry run" in out and "blocks code changed: counter" in out
    assert main(["online-change", str(running.config), "--url", running.url,
                 "--token", TOKEN]) == 0
    out = capsys.readouterr().out
    assert "online change applied" in out, out
    switch_cycle = int(re.search(r"cycle (\d+)", out).group(1))  # type: ignore[union-attr]
    # +1 per cycle before the switch (count = cycles run), +3 per cycle after it.
    _wait("cycles after the switch", lambda: running.count() > switch_cycle + 30)
    count = running.count()
    assert (count - switch_cycle) % 3 == 0, (count, switch_cycle)
    status = running.get("api/status")
    assert status["online_change"]["count"] == 1
    assert status["online_change"]["last"]["by"].endswith("plc online-change)")
    assert not [f for f in status["faults"] if f["severity"] == "ERROR"]

    # Refused: a task interval needs a restart; exit 2, the PLC untouched.
    write_files(running.folder, running.module, step=5, interval_ms=20)
    assert main(["online-change", str(running.config), "--url", running.url,
                 "--token", TOKEN]) == 2
    err = capsys.readouterr().err
    assert "refused" in err and "tasks.main.interval_ms" in err and "needs a restart" in err
    before = running.count()
    _wait("more cycles", lambda: running.count() >= before + 30)
    assert (running.count() - switch_cycle) % 3 == 0  # still the +3 program

    # No token: exit 2; nobody at the address: exit 1.
    monkeypatch.delenv("PLC_HMI_TOKEN", raising=False)
    assert main(["online-change", str(running.config), "--url", running.url]) == 2
    assert "token" in capsys.readouterr().err
    assert main(["online-change", str(running.config), "--url", "http://127.0.0.1:9/",
                 "--token", TOKEN]) == 1
    assert "no PLC answers" in capsys.readouterr().err

    running.process.send_signal(signal.SIGINT)
    assert running.process.wait(30) == 0
    report = json.loads((running.folder / "report.json").read_text())
    changes = report["online_changes"]
    assert changes["applied"] == 1
    assert [c["outcome"] for c in changes["changes"]] == ["applied", "refused"]
    assert changes["changes"][0]["files"]
