"""``plc estimate``: the project's pose estimator alone, offline, on a recording."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from function_blocks.acquisition.calibration import HallCalibration
from io_config.project import Project
from runtime.errors import ConfigError
from tools.commands.console import progress_line
from tools.run.project_loading import load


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


def load_calibration_file(path: str, channels: int) -> HallCalibration:
    """Read a ``hall_calibration`` file (``plc calibrate`` writes them).

    Raises
    ------
    ConfigError
        ``FILE:LINE:COL: key: message`` for every problem of the file.
    """
    from function_blocks.acquisition.calibration import CalibrationFileError, parse_calibration
    from io_config.diagnostics import Diagnostics
    from io_config.yaml_source import load_yaml_file

    diag = Diagnostics(default_file=path)
    data = load_yaml_file(Path(path), diag)
    diag.raise_if_any()
    try:
        return parse_calibration(data, channels)
    except CalibrationFileError as err:
        for key, message in err.problems:
            diag.add(_key_path(key), message)
        diag.raise_if_any()
        raise


def estimate_command(config: str, overrides: list[str], input_path: str, output_path: str,
                     block: str | None, calibration: str | None = None) -> int:
    """Run the estimator on READINGS and write POSES; returns the exit code.

    Exit 0 when every row was estimated, 1 when some rows were bad or lost (the POSES
    file is complete either way: one row per input row).
    """
    from tools.commands.estimate_offline import estimate_csv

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

    cal = None
    if calibration is not None:
        cal = load_calibration_file(calibration, int(str(params.get("rows", 5)))
                                    * int(str(params.get("cols", 5))))
    summary = estimate_csv(input_path, output_path, params, progress, calibration=cal)
    wall = time.perf_counter() - t0
    print(f"{output_path}: {summary.rows} poses in {wall:.2f} s ({summary.ok} ok, "
          f"{summary.not_converged} not converged, {summary.lost} lost, "
          f"{summary.bad_rows} bad rows, {summary.cold_starts} cold starts)")
    for message in summary.messages[:20]:
        print(f"warning: {message}", file=sys.stderr)
    return 0 if summary.bad_rows == 0 and summary.lost == 0 else 1


def _key_path(key: str) -> tuple[str | int, ...]:
    from io_config.overrides import parse_key_path

    try:
        return parse_key_path(key) if key else ()
    except ValueError:
        return (key,)
