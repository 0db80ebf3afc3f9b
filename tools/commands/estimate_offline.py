"""``plc estimate``: the pose estimator alone, offline, from a CSV of Hall readings.

READINGS: header ``t_s,hes00,...,hes24`` (any column order, extra columns ignored;
3-axis arrays use ``hesNN_x, hesNN_y, hesNN_z``), Bz in mT with the background
removed, one row per sample. POSES: header
``t_s,x_mm,y_mm,z_mm,theta_deg,phi_deg,residual_mT,iterations,status,note``, one row
per input row, array frame; the first sample is cold-started, and so is the sample
after a lost track.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from function_blocks.acquisition.calibration import HallCalibration
from function_blocks.magnetics.estimate_result import EstimateStatus
from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.lm_block import LmPoseEstimator
from function_blocks.magnetics.tracker import PoseTracker
from runtime.errors import PlcError

POSES_HEADER = ("t_s", "x_mm", "y_mm", "z_mm", "theta_deg", "phi_deg",
                "residual_mT", "iterations", "status", "note")


class ReadingsError(PlcError):
    """A readings file cannot be read or has a bad header or row (``FILE:LINE: ...``)."""


class BadRowPolicy(Enum):
    """What to do with a row that has the wrong column count or a non-number."""

    SKIP = "skip"
    """Write a POSES row with status LOST and the reason in ``note``; go on."""
    RAISE = "raise"
    """Stop with :class:`ReadingsError` naming file and line."""


@dataclass
class OfflineSummary:
    """Counts of one offline run.

    Attributes
    ----------
    rows
        Data rows read (= rows written).
    ok, not_converged, lost
        Rows per status (bad rows count as lost).
    bad_rows
        Rows that could not be parsed.
    cold_starts
        Samples that needed a cold start.
    messages
        ``FILE:LINE: reason`` of each bad row (first 100).
    """

    rows: int = 0
    ok: int = 0
    not_converged: int = 0
    lost: int = 0
    bad_rows: int = 0
    cold_starts: int = 0
    messages: list[str] = field(default_factory=list)


def build_estimator(settings: Mapping[str, Any] | None) -> LmEstimator:
    """Estimator from the parameters of an ``LmPoseEstimator`` block.

    Parameters
    ----------
    settings
        Block parameters by name (``model``, ``remanence_T``, ``rows``, ...); missing
        ones take the block defaults.

    Raises
    ------
    ReadingsError
        For an unknown parameter or a value outside its limits.
    """
    try:
        block = LmPoseEstimator("estimate", dict(settings or {}))
    except ValueError as err:
        raise ReadingsError(f"estimator settings: {err}") from err
    return block.estimator()


def estimate_csv(input_path: str | Path, output_path: str | Path,
                 settings: Mapping[str, Any] | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 on_bad_row: BadRowPolicy = BadRowPolicy.SKIP,
                 calibration: HallCalibration | None = None) -> OfflineSummary:
    """Estimate one pose per readings row and write the POSES file.

    Parameters
    ----------
    input_path
        READINGS CSV.
    output_path
        POSES CSV to write (overwritten).
    settings
        ``LmPoseEstimator`` parameters (see :func:`build_estimator`).
    progress
        Called as ``progress(rows_done, rows_total)`` every 100 rows and at the end.
    on_bad_row
        Policy for unparsable rows.
    calibration
        Hall calibration applied to each row, ``gain * (reading - offset_mT)`` (the
        acquisition block's form), before the estimator sees it.

    Returns
    -------
    OfflineSummary

    Raises
    ------
    ReadingsError
        Unreadable file, missing columns, or a bad row under ``BadRowPolicy.RAISE``.
    """
    estimator = build_estimator(settings)
    tracker = PoseTracker(estimator, recover_in_same_sample=True)
    src = str(input_path)
    lines = _read_lines(input_path)
    t_col, cols, n_cols = _columns(src, lines, estimator)
    summary = OfflineSummary()
    data_rows = [(lineno, row) for lineno, row in enumerate(lines[1:], start=2)
                 if row and any(cell.strip() for cell in row)]
    total = len(data_rows)
    try:
        out = open(output_path, "w", newline="", encoding="utf-8")  # noqa: SIM115
    except OSError as err:
        raise ReadingsError(f"{output_path}: cannot write poses: {err}") from err
    with out:
        writer = csv.writer(out)
        writer.writerow(POSES_HEADER)
        for done, (lineno, row) in enumerate(data_rows, start=1):
            parsed = _parse_row(row, n_cols, t_col, cols)
            if isinstance(parsed, str):
                reason = f"{src}:{lineno}: {parsed}"
                if on_bad_row is BadRowPolicy.RAISE:
                    raise ReadingsError(reason)
                summary.bad_rows += 1
                summary.lost += 1
                if len(summary.messages) < 100:
                    summary.messages.append(reason)
                t_text = row[t_col].strip() if len(row) > t_col else ""
                writer.writerow([t_text, "nan", "nan", "nan", "nan", "nan", "nan", 0,
                                 int(EstimateStatus.LOST), parsed])
            else:
                t_s, readings = parsed
                if calibration is not None:
                    readings = calibration.gain * (readings - calibration.offset_mT)
                writer.writerow(_estimate_row(tracker, t_s, readings, summary))
            summary.rows += 1
            if progress is not None and (done % 100 == 0 or done == total):
                progress(done, total)
    return summary


def _read_lines(input_path: str | Path) -> list[list[str]]:
    """The CSV rows of a readings file (raises :class:`ReadingsError`)."""
    try:
        with open(input_path, newline="", encoding="utf-8") as handle:
            lines = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ReadingsError(f"{input_path}: cannot read readings: {err}") from err
    if not lines:
        raise ReadingsError(f"{input_path}:1: empty file, expected a header 't_s,hes00,...'")
    return lines


def _columns(src: str, lines: list[list[str]], estimator: LmEstimator
             ) -> tuple[int, np.ndarray, int]:
    """(time column, reading columns in the array's order, column count) of the header."""
    array = estimator.array
    header = [name.strip() for name in lines[0]]
    if array.three_axis:
        wanted = [f"{n}_{c}" for n in array.names for c in "xyz"]
    else:
        wanted = list(array.names)
    index = {name: i for i, name in enumerate(header)}
    missing = [name for name in ["t_s", *wanted] if name not in index]
    if missing:
        raise ReadingsError(
            f"{src}:1: missing columns {', '.join(missing[:8])}"
            f"{' ...' if len(missing) > 8 else ''} (found {', '.join(header[:6])} ...)")
    return index["t_s"], np.array([index[name] for name in wanted]), len(header)


def _estimate_row(tracker: PoseTracker, t_s: float, readings: np.ndarray,
                  summary: OfflineSummary) -> list[Any]:
    """One POSES row for one sample, counted in ``summary``."""
    result = tracker.step(readings)
    summary.cold_starts += int(result.cold_started)
    if result.status is EstimateStatus.OK:
        summary.ok += 1
    elif result.status is EstimateStatus.NOT_CONVERGED:
        summary.not_converged += 1
    else:
        summary.lost += 1
    p = result.pose
    return [_fmt(t_s), _fmt(p.position_mm[0]), _fmt(p.position_mm[1]),
            _fmt(p.position_mm[2]), _fmt(p.theta_deg), _fmt(p.phi_deg),
            _fmt(result.residual_rms_mT), result.iterations, int(result.status),
            result.message]


def _parse_row(row: list[str], n_cols: int, t_col: int,
               cols: np.ndarray) -> tuple[float, np.ndarray] | str:
    """(t_s, readings) or the reason the row is bad."""
    if len(row) != n_cols:
        return f"expected {n_cols} columns, found {len(row)}"
    try:
        t_s = float(row[t_col])
        readings = np.array([float(row[c]) for c in cols])
    except ValueError as err:
        return f"not a number: {err}"
    if not math.isfinite(t_s):
        return f"t_s is not finite: {row[t_col].strip()!r}"
    # NaN readings are kept: the estimator treats them as invalid channels.
    return t_s, readings


def _fmt(value: float) -> str:
    return f"{float(value):.6f}" if math.isfinite(float(value)) else "nan"
