"""A machine too slow for a project's cycle is one line at start-up, exit 2 (not a
watchdog fault later); a machine that keeps up runs on."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BLOCK = '''
import time

from runtime.function_block import CycleContext, FunctionBlock, Param
from runtime.iec_types import IecType


class Burner(FunctionBlock):
    """Burns ``ms`` of host time per call (a program too heavy for its cycle)."""

    ms = Param[float](IecType.LREAL, default=0.0)

    def call(self, ctx: CycleContext) -> None:
        end = time.perf_counter() + self.ms / 1000.0
        while time.perf_counter() < end:
            pass
'''


def _run(tmp_path: Path, burn_ms: float) -> subprocess.CompletedProcess[str]:
    (tmp_path / "burner.py").write_text(BLOCK)
    project = tmp_path / "heavy.yaml"
    project.write_text(
        "tasks:\n"
        "  main: {interval_ms: 10, watchdog_ms: 10, blocks: [load]}\n"
        "blocks:\n"
        f"  load: {{type: 'burner:Burner', params: {{ms: {burn_ms}}}}}\n")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    return subprocess.run([sys.executable, "-m", "tools.cli", "run", str(project),
                           "--duration", "2", "--no-hmi"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def test_too_slow_is_one_line_at_start_up_with_the_measured_cost(tmp_path: Path) -> None:
    out = _run(tmp_path, 14.0)
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = [ln for ln in out.stderr.splitlines() if "too slow" in ln]
    assert len(lines) == 1, out.stderr
    assert "task 'main'" in lines[0] and "10 ms watchdog" in lines[0]
    cost = float(lines[0].split("costs ")[1].split(" ms")[0])
    assert cost >= 13.0, lines[0]
    assert "watchdog:" not in out.stderr and "Traceback" not in out.stderr
    assert "PLC ERROR" not in out.stdout


def test_a_machine_that_keeps_up_runs_on(tmp_path: Path) -> None:
    out = _run(tmp_path, 0.5)
    assert out.returncode == 0, (out.stdout, out.stderr)
    assert "too slow" not in out.stderr
    assert "PLC RUN after 2.00 s" in out.stdout
