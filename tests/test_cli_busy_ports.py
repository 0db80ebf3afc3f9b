"""A port that another program holds is one line naming it, what wanted it and the key
or option that moves it, exit 2 (no traceback, no 'internal error'). The simulated
devices take ports the OS assigns, so only the PLC's own servers can collide."""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONVEYOR = ROOT / "io_config" / "conveyor_demo.yaml"


@pytest.fixture
def busy_port() -> Iterator[int]:
    """A loopback port that a listening socket holds for the test."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen(1)
    try:
        yield int(sock.getsockname()[1])
    finally:
        sock.close()


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "tools.cli", "run", str(CONVEYOR),
                           "--virtual-time", "--duration", "0.5", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def _assert_one_clear_line(out: subprocess.CompletedProcess[str], *names: str) -> None:
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "internal error" not in out.stderr and "Traceback" not in out.stderr
    line = next(ln for ln in out.stderr.splitlines() if "already in use" in ln)
    for name in names:
        assert name in line, line


def test_modbus_server_port_in_use(busy_port: int) -> None:
    out = _run("--no-hmi", "--set", f"modbus_server.port={busy_port}")
    _assert_one_clear_line(out, f"127.0.0.1:{busy_port}", "Modbus TCP server",
                           "--set modbus_server.port=")


def test_hmi_port_in_use(busy_port: int) -> None:
    out = _run("--hmi", f"127.0.0.1:{busy_port}", "--set", f"modbus_server.port={_free_port()}")
    _assert_one_clear_line(out, f"127.0.0.1:{busy_port}", "HMI", "--hmi HOST:PORT", "--no-hmi")
