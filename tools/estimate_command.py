"""``plc estimate``: the project's pose estimator alone, offline, on a recording."""

from __future__ import annotations

import sys
import time

from io_config.project import Project
from runtime.errors import ConfigError
from tools.console import progress_line
from tools.project_loading import load


def estimator_params(project: Project, block: str | None) -> dict[str, object]:
    """Parameters of the project's ``LmPoseEstimator`` block (``block`` or the first).

    Raises
    ------
    ConfigError
        When the project has no such block.
    """
    from function_blocks.magnetics.lm_block import LmPoseEstimator

    candidates = [b for b, spec in project.blocks.items() if issubclass(spec.cls, LmPoseEstimator)]
    if block is not None:
        if block not in candidates:
            raise ConfigError([f"--block:1:1: block: expected one of the estimator blocks "
                               f"{candidates}, found {block!r}"])
        return dict(project.blocks[block].params)
    if not candidates:
        raise ConfigError([f"{project.path}:1:1: blocks: expected an LmPoseEstimator block "
                           "(function_blocks.magnetics.lm_block:LmPoseEstimator)"])
    return dict(project.blocks[candidates[0]].params)


def estimate_command(config: str, overrides: list[str], input_path: str, output_path: str,
                     block: str | None) -> int:
    """Run the estimator on READINGS and write POSES; returns the exit code.

    Exit 0 when every row was estimated, 1 when some rows were bad or lost (the POSES
    file is complete either way: one row per input row).
    """
    from tools.estimate_offline import estimate_csv

    project = load(config, overrides)
    params = estimator_params(project, block)
    t0 = time.perf_counter()
    tty = sys.stderr.isatty()
    last = [0.0]

    def progress(done: int, total: int) -> None:
        now = time.perf_counter()
        if done == total or now - last[0] > (0.2 if tty else 2.0):
            last[0] = now
            rate = done / max(now - t0, 1e-9)
            progress_line(f"estimate: {done}/{total} rows ({100.0 * done / max(total, 1):.0f}%)"
                          f", {rate:.0f} rows/s", final=done == total and tty)

    summary = estimate_csv(input_path, output_path, params, progress)
    wall = time.perf_counter() - t0
    print(f"{output_path}: {summary.rows} poses in {wall:.2f} s ({summary.ok} ok, "
          f"{summary.not_converged} not converged, {summary.lost} lost, "
          f"{summary.bad_rows} bad rows, {summary.cold_starts} cold starts)")
    for message in summary.messages[:20]:
        print(f"warning: {message}", file=sys.stderr)
    return 0 if summary.bad_rows == 0 and summary.lost == 0 else 1
