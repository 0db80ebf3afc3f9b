"""``plc check-cycle --load``: stress beside the PLC, as ``cyclictest`` runs beside ``stress-ng``.

``cpu:N``
    N busy processes at normal priority (a pure-Python spin each), so the PLC's
    cycle competes for the cores with ordinary work.
``io``
    One process writing and fsyncing 1 MiB blocks to a file in the temporary
    directory (64 MiB at most on disk, removed at the end).
``hmi``
    The project's web HMI served beside the PLC and open in headless Chromium
    (tools/compliance/chromium.py), streaming live values, as an operator's screen would.

Every load runs in child processes this module starts and ends (stdin closed, then
terminate, then kill, each with a bound); nothing else on the machine is touched.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from runtime.errors import ConfigError, PlcError

#: The module the load processes run (``python -m``).
LOAD_WORKERS = "tools.compliance.load_workers"

READY_TIMEOUT_S = 90.0
"""How long a load process may take to report ``ready`` (Chromium's start included)."""


_SPIN = ("import os, sys, threading\n"
         "threading.Thread(target=lambda: (sys.stdin.read(), os._exit(0)), daemon=True).start()\n"
         "while True:\n    pass\n")
"""A busy loop that ends when its stdin closes (the reader thread gets the GIL in turn)."""


class LoadKind(Enum):
    """Kinds of background load."""

    CPU = "cpu"
    IO = "io"
    HMI = "hmi"


@dataclass(frozen=True)
class LoadSpec:
    """One ``--load`` option: the kind and, for ``cpu``, the number of processes."""

    kind: LoadKind
    count: int = 1

    def __str__(self) -> str:
        return f"cpu:{self.count}" if self.kind is LoadKind.CPU else self.kind.value


def parse_loads(texts: Sequence[str]) -> list[LoadSpec]:
    """``["cpu:2", "io"]`` -> load specs.

    Raises
    ------
    ConfigError
        For an unknown kind or a bad count (all problems at once).
    """
    specs: list[LoadSpec] = []
    issues: list[str] = []
    for text in texts:
        kind_s, _, count_s = text.partition(":")
        try:
            kind = LoadKind(kind_s.strip().lower())
        except ValueError:
            issues.append(f"--load:1:1: load: expected cpu:N, io or hmi, found {text!r}")
            continue
        if kind is LoadKind.CPU:
            try:
                count = int(count_s)
                if not 1 <= count <= 64:
                    raise ValueError(count)
            except ValueError:
                issues.append(f"--load:1:1: load: expected cpu:N with N in 1..64, found "
                              f"{text!r}")
                continue
            specs.append(LoadSpec(kind, count))
        elif count_s:
            issues.append(f"--load:1:1: load: {kind.value} takes no count, found {text!r}")
        else:
            specs.append(LoadSpec(kind))
    if issues:
        raise ConfigError(issues)
    return specs


@dataclass
class LoadRecord:
    """What load ran, for the report."""

    specs: list[LoadSpec] = field(default_factory=list)
    processes: int = 0
    notes: list[str] = field(default_factory=list)
    pids: list[int] = field(default_factory=list)
    """Process ids of the load processes started (all ended when the load ends)."""

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        return {"loads": [str(s) for s in self.specs] or ["none"],
                "processes": self.processes, "notes": list(self.notes)}

    def describe(self) -> str:
        """``cpu:2 + io`` or ``none``."""
        return " + ".join(str(s) for s in self.specs) or "none"


def _start(args: list[str], wait_ready: bool) -> subprocess.Popen[str]:
    proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    if wait_ready:
        assert proc.stdout is not None
        deadline = time.monotonic() + READY_TIMEOUT_S
        line = ""
        # readline blocks; the child prints "ready" or exits (EOF) on failure.
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line or line.strip() == "ready":
                break
        if line.strip() != "ready":
            _stop([proc])
            raise PlcError(f"load process {' '.join(args[1:])} did not start "
                           f"(exit code {proc.poll()})")
    return proc


def _stop(procs: Sequence[subprocess.Popen[str]]) -> list[str]:
    """End our own children: close stdin, then terminate, then kill. Returns their output."""
    outputs: list[str] = []
    for p in procs:
        with contextlib.suppress(OSError, ValueError):
            if p.stdin is not None:
                p.stdin.close()
    for p in procs:
        try:
            p.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            p.terminate()
            try:
                p.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5.0)
        if p.stdout is not None:
            with contextlib.suppress(OSError, ValueError):
                outputs.append(p.stdout.read())
                p.stdout.close()
    return outputs


class MachineLoad:
    """The ``cpu`` and ``io`` loads of ``specs``, started and stopped on request.

    :meth:`start` does not wait for the processes to be up (it may be called
    between two PLC cycles); :meth:`stop` notes any that ended early.
    """

    def __init__(self, specs: Sequence[LoadSpec], record: LoadRecord) -> None:
        self.specs = [s for s in specs if s.kind in (LoadKind.CPU, LoadKind.IO)]
        self.record = record
        self._procs: list[subprocess.Popen[str]] = []
        self._tmp: tempfile.TemporaryDirectory[str] | None = None

    def start(self) -> None:
        """Start every process of the load (idempotent)."""
        if self._procs or not self.specs:
            return
        notes: list[str] = []
        for spec in self.specs:
            if spec.kind is LoadKind.CPU:
                for _ in range(spec.count):
                    self._procs.append(_start([sys.executable, "-c", _SPIN], False))
                notes.append(f"{spec.count} busy process(es) at normal priority")
            else:
                self._tmp = tempfile.TemporaryDirectory(prefix="plc-load-io-")
                self._procs.append(_start([sys.executable, "-m", LOAD_WORKERS, "io",
                                           self._tmp.name], False))
                notes.append(f"disk writer: 1 MiB blocks with fsync in {self._tmp.name}")
        for n in notes:
            if n not in self.record.notes:
                self.record.notes.append(n)
        self.record.processes = max(self.record.processes, len(self._procs))
        self.record.pids.extend(p.pid for p in self._procs)

    def stop(self) -> None:
        """End the processes (idempotent); a note for any that had ended by itself."""
        for p in self._procs:
            code = p.poll()
            if code is not None:
                self.record.notes.append(f"a load process ended early (exit code {code}, "
                                         f"pid {p.pid})")
        _stop(self._procs)
        self._procs = []
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


@contextlib.contextmanager
def machine_load(specs: Sequence[LoadSpec], record: LoadRecord) -> Iterator[MachineLoad]:
    """Run the ``cpu`` and ``io`` loads of ``specs`` for the duration of the block."""
    load = MachineLoad(specs, record)
    record.specs = list(specs)
    try:
        load.start()
        yield load
    finally:
        load.stop()


@contextlib.contextmanager
def hmi_load(plc: Any, project: Any, record: LoadRecord) -> Iterator[None]:
    """Serve the project's HMI for ``plc`` and keep it open in headless Chromium."""
    from hmi.web.server import HmiServer
    from tools.compliance.chromium import chromium_available

    if not chromium_available():
        raise PlcError("--load hmi needs Debian's Chromium (/usr/bin/chromium) and "
                       "playwright for Python")
    server = HmiServer(plc, project.section("hmi"), host="127.0.0.1", port=0)
    server.start()
    proc: subprocess.Popen[str] | None = None
    try:
        proc = _start([sys.executable, "-m", LOAD_WORKERS, "hmi",
                       f"{server.url}#token={server.token}"], True)
        record.pids.append(proc.pid)
        yield
    finally:
        outputs = _stop([proc]) if proc is not None else []
        server.stop()
        messages = [ln for out in outputs for ln in out.splitlines()
                    if ln.startswith("messages ")]
        if messages:
            record.notes.append(f"HMI in headless Chromium: {messages[-1].split()[1]} stream "
                                "messages received")
