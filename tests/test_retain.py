"""Retain variables: slots, restore, mismatches, SIGKILL at random moments, the CLI."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from machine_rig import ROOT

from io_config.builder import build_plc
from runtime.clock import VirtualClock
from runtime.faults import Severity
from runtime.retain import encode_slot, newest, read_slot, slot_paths
from tools.cli import main
from tools.run.project_loading import load

BLOCK = '''
import numpy as np

from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class Step(FunctionBlock):
    """n := n + 1 each cycle, and every element of ``fill`` := n (one consistent state)."""

    n_in = Input[int](IecType.DINT)
    n = Output[int](IecType.DINT)
    fill = Output[np.ndarray](IecType.LREAL, shape=None)
    gain = Param[float](IecType.LREAL, default=1.0, minimum=0.0, maximum=100.0)

    def call(self, ctx: CycleContext) -> None:
        self.n = self.n_in + 1
        self.fill[:] = float(self.n)
'''

PROJECT = '''
project: {name: retain-test}
plc:
  retain: {file: state/plc.retain, interval_ms: INTERVAL, parameters: [step.gain],
           virtual_clock: true}
tasks:
  main: {interval_ms: 10, blocks: [step]}
variables:
  n: {type: DINT, retain: true}
  fill: {type: "ARRAY[0..SIZE] OF LREAL", retain: true}
  plain: {type: LREAL, initial: 5.0}
blocks:
  step: {type: "retain_block:Step", inputs: {n_in: n}, outputs: {n: n, fill: fill}}
'''


@pytest.fixture
def project_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    (tmp_path / "retain_block.py").write_text(BLOCK)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    sys.modules.pop("retain_block", None)


def _config(directory: Path, interval_ms: float = 10.0, size: int = 7,
            text: str = PROJECT) -> Path:
    path = directory / "retain.yaml"
    path.write_text(text.replace("INTERVAL", str(interval_ms)).replace("SIZE", str(size - 1)))
    return path


def _run(config: Path, seconds: float, overrides: list[str] | None = None) -> tuple[
        int, list[tuple[str, Severity]]]:
    plc = build_plc(load(str(config), overrides), VirtualClock())
    try:
        plc.run(seconds)
        n = int(plc.image["n"].value)
    finally:
        plc.close()
    return n, [(f.code, f.severity) for f in plc.faults]


def test_values_survive_a_clean_stop_and_are_restored_before_the_first_cycle(
        project_dir: Path) -> None:
    config = _config(project_dir, interval_ms=1000.0)
    n, faults = _run(config, 0.5)
    assert n == 50 and faults == [("retain_empty", Severity.INFO)]
    best, _ = newest(project_dir / "state" / "plc.retain")
    assert best is not None and best.payload is not None
    assert best.payload["items"]["n"]["value"] == 50  # the stop wrote the final state
    n, faults = _run(config, 0.2)
    assert n == 70 and faults == []  # restored before cycle 1: 50 + 20 cycles


def test_parameters_are_retained_and_checked_when_restored(project_dir: Path) -> None:
    config = _config(project_dir)
    plc = build_plc(load(str(config)), VirtualClock())
    try:
        plc.run(0.05)
        plc.write_variable("step.gain", 7.5)
        plc.run(0.05)
    finally:
        plc.close()
    plc = build_plc(load(str(config)), VirtualClock())
    try:
        plc.run(0.01)
        assert next(iter(plc.blocks())).__dict__["gain"] == 7.5
    finally:
        plc.close()
    # A saved value the block refuses now (its limit was lowered) keeps the initial one.
    text = PROJECT.replace("maximum=100.0", "maximum=100.0")
    (project_dir / "retain_block.py").write_text(BLOCK.replace("maximum=100.0", "maximum=5.0"))
    sys.modules.pop("retain_block", None)
    _, faults = _run(_config(project_dir, text=text), 0.01)
    assert ("retain_refused", Severity.WARNING) in faults


def test_a_torn_newest_slot_falls_back_to_the_other_one(project_dir: Path) -> None:
    config = _config(project_dir)
    _run(config, 0.2)
    _run(config, 0.2)  # each run writes at least once: both slots hold a state
    file = project_dir / "state" / "plc.retain"
    best, slots = newest(file)
    assert best is not None and all(s.payload is not None for s in slots)
    older = min(slots, key=lambda s: s.sequence)
    data = best.path.read_bytes()
    best.path.write_bytes(data[: len(data) // 2])  # a write cut by a power loss
    assert "truncated" in read_slot(best.path).problem
    n_old = older.payload["items"]["n"]["value"] if older.payload else None
    plc = build_plc(load(str(config)), VirtualClock())
    try:
        plc.run(0.01)
        assert int(plc.image["n"].value) == n_old + 1
    finally:
        plc.close()
    first = plc.faults[0]
    assert (first.code, first.severity) == ("retain_slot_invalid", Severity.WARNING)


def test_both_slots_corrupt_give_initial_values_and_a_warning(project_dir: Path) -> None:
    config = _config(project_dir)
    _run(config, 0.2)
    _run(config, 0.2)
    for path in slot_paths(project_dir / "state" / "plc.retain"):
        raw = bytearray(path.read_bytes())
        raw[-3] ^= 0xFF  # one flipped byte: the CRC no longer matches
        path.write_bytes(bytes(raw))
        assert "CRC" in read_slot(path).problem
    n, faults = _run(config, 0.1)
    assert n == 10
    assert faults.count(("retain_slot_invalid", Severity.WARNING)) == 2


def test_a_changed_variable_set_is_reported_per_variable(project_dir: Path) -> None:
    _run(_config(project_dir), 0.1)
    changed = (PROJECT.replace("n: {type: DINT, retain: true}",
                               "n: {type: LINT, retain: true}")
               .replace("plain: {type: LREAL, initial: 5.0}",
                        "plain: {type: LREAL, initial: 5.0, retain: true}"))
    (project_dir / "retain_block.py").write_text(BLOCK.replace("IecType.DINT", "IecType.LINT"))
    sys.modules.pop("retain_block", None)
    plc = build_plc(load(str(_config(project_dir, size=9, text=changed))), VirtualClock())
    try:
        plc.run(0.01)
        messages = {f.message.split(":")[0]: f.message for f in plc.faults
                    if f.code == "retain_mismatch"}
    finally:
        plc.close()
    assert "retyped from DINT to LINT" in messages["n"]
    assert "resized from [7] to [9]" in messages["fill"]
    assert "not in the retain file" in messages["plain"]
    assert int(plc.image["n"].value) == 1  # not restored: initial 0, one cycle


def test_a_foreign_file_is_never_a_crash(tmp_path: Path) -> None:
    path = tmp_path / "x.retain.0"
    for content in (b"", b"PLCRETAIN1\n", os.urandom(300), b"PLCRETAIN1\n" + bytes(16)):
        path.write_bytes(content)
        assert read_slot(path).payload is None
    path.write_bytes(encode_slot(3, {"items": {}}))
    assert read_slot(path).sequence == 3


def _child(config: Path) -> None:
    """Run on the virtual clock, writing the retain file every cycle, until killed."""
    try:
        plc = build_plc(load(str(config)), VirtualClock())
        plc.run(1e6)
    finally:
        os._exit(0)


def test_sigkill_at_random_moments_never_leaves_a_torn_or_stale_state(
        project_dir: Path) -> None:
    # A 2000-element array makes each write ~40 kB, so many kills land mid-write.
    config = _config(project_dir, interval_ms=10.0, size=2000)
    load(str(config))  # imports the block before forking
    file = project_dir / "state" / "plc.retain"
    rng = random.Random(7)
    previous = 0
    for _ in range(50):
        pid = os.fork()
        if pid == 0:
            _child(config)
        deadline = time.monotonic() + 30.0
        while newest(file)[0] is None and time.monotonic() < deadline:
            time.sleep(0.01)  # the first child's first write (a bound, not a timing check)
        time.sleep(rng.uniform(0.0, 0.2))
        before, _ = newest(file)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        best, slots = newest(file)
        assert best is not None and best.payload is not None, [s.problem for s in slots]
        # Never older than the newest complete state on disk just before the kill.
        if before is not None:
            assert best.sequence >= before.sequence
        items = best.payload["items"]
        n = items["n"]["value"]
        assert items["fill"]["value"] == [float(n)] * 2000  # one state, never a mix
        assert n >= previous  # each run resumed from what the last one left
        previous = n
    assert previous > 0


def test_retain_show_and_clear(project_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = _config(project_dir)
    assert main(["retain", "show", str(config)]) == 0
    assert "missing" in capsys.readouterr().out
    _run(config, 0.1)
    assert main(["retain", "show", str(config)]) == 0
    out = capsys.readouterr().out
    assert "valid, sequence" in out and "n " in out and "10" in out
    assert main(["retain", "clear", str(config)]) == 0
    assert "removed" in capsys.readouterr().out
    assert all(not p.exists() for p in slot_paths(project_dir / "state" / "plc.retain"))


def test_retain_needs_a_file_and_known_parameters(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("tasks:\n  main: {interval_ms: 10}\nplc:\n  retain:\n"
                   "    parameters: [nope.gain]\nvariables:\n"
                   "  n: {type: DINT, retain: true}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "retained values need a file" in err
    assert "plc.retain.parameters[0]: expected a block parameter" in err


def test_sigkill_of_plc_run_then_restart_restores(project_dir: Path) -> None:
    config = _config(project_dir, interval_ms=50.0)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(project_dir)]))
    proc = subprocess.Popen([sys.executable, "-m", "tools.cli", "run", str(config),
                             "--virtual-time", "--duration", "100000", "--no-hmi"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    file = project_dir / "state" / "plc.retain"
    deadline = time.monotonic() + 60.0
    try:
        while newest(file)[0] is None:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no retain slot was written"
            time.sleep(0.05)
        time.sleep(0.3)
        proc.kill()
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    best, _ = newest(file)
    assert best is not None and best.payload is not None
    saved = best.payload["items"]["n"]["value"]
    done = subprocess.run([sys.executable, "-m", "tools.cli", "run", str(config),
                           "--virtual-time", "--duration", "0.1", "--no-hmi", "--quiet",
                           "--report", str(project_dir / "r.json")], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    report = json.loads((project_dir / "r.json").read_text())
    assert report["retain"]["items"] == 3
    best, _ = newest(file)
    assert best is not None and best.payload is not None
    assert best.payload["items"]["n"]["value"] == saved + 10
