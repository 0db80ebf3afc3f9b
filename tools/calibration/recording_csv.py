"""CAL.csv, the recording of a self-calibration pattern: read, group by position, write.

Header ``t_s,ee_x_mm,ee_y_mm,hes00,...,hes24`` (any column order, extra columns
ignored): one row per sample, Bz in mT with the baseline removed (the readings format
of ``plc estimate``) and the array translation (FK of the drive feedback) at that
sample. Consecutive samples within ``tolerance_mm`` of the first sample of their
group are one position; positions with fewer than ``min_samples`` samples (the robot
moving between positions) are dropped, and each remaining one is averaged.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import ConfigError

EE_COLUMNS = ("ee_x_mm", "ee_y_mm")


@dataclass(frozen=True)
class PositionAverages:
    """The recording reduced to one averaged reading per array position.

    Attributes
    ----------
    ee_xy_mm
        Mean array translation of each position, (K, 2) mm.
    readings_mT
        Mean reading per channel, (K, n) mT (nan where a channel had no finite sample).
    sem_mT
        Standard error of each mean, (K, n) mT (nan with fewer than 2 samples).
    samples
        Samples averaged per position, (K,).
    dropped_samples
        Samples in positions too short to count (moves).
    """

    ee_xy_mm: np.ndarray
    readings_mT: np.ndarray
    sem_mT: np.ndarray
    samples: np.ndarray
    dropped_samples: int

    def noise_of_mean_mT(self) -> float:
        """Median standard error of the averaged readings, mT (nan when unknown)."""
        finite = self.sem_mT[np.isfinite(self.sem_mT)]
        return float(np.median(finite)) if finite.size else float("nan")


def read_calibration_csv(path: str | Path, channel_names: Sequence[str]) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """(t_s (T,), ee_xy_mm (T, 2), readings_mT (T, n)) of a CAL.csv.

    Raises
    ------
    ConfigError
        Every problem as ``FILE:LINE: message`` (missing columns, wrong column count,
        a cell that is not a number), the first 20 of them.
    """
    src = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            lines = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ConfigError([f"{src}:1: cannot read the recording: {err}"]) from None
    if not lines:
        raise ConfigError([f"{src}:1: empty file, expected a header "
                           "'t_s,ee_x_mm,ee_y_mm,hes00,...'"])
    header = [name.strip() for name in lines[0]]
    index = {name: i for i, name in enumerate(header)}
    wanted = ["t_s", *EE_COLUMNS, *channel_names]
    missing = [name for name in wanted if name not in index]
    if missing:
        raise ConfigError([f"{src}:1: missing columns {', '.join(missing[:8])}"
                           f"{' ...' if len(missing) > 8 else ''} (the header is "
                           f"t_s,ee_x_mm,ee_y_mm,{channel_names[0]},...)"])
    cols = [index[name] for name in wanted]
    problems: list[str] = []
    rows: list[list[float]] = []
    for lineno, row in enumerate(lines[1:], start=2):
        if not row or not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            problems.append(f"{src}:{lineno}: expected {len(header)} columns, found {len(row)}")
            continue
        values: list[float] = []
        for c in cols:
            cell = row[c].strip()
            try:
                values.append(float(cell))
            except ValueError:
                problems.append(f"{src}:{lineno}: {header[c]}: expected a number, found "
                                f"{cell!r}")
                break
        else:
            if not all(math.isfinite(v) for v in values[:3]):
                problems.append(f"{src}:{lineno}: t_s, ee_x_mm and ee_y_mm must be finite")
                continue
            rows.append(values)
        if len(problems) >= 20:
            break
    if problems:
        raise ConfigError(problems)
    if not rows:
        raise ConfigError([f"{src}:2: no samples after the header"])
    data = np.array(rows)
    return data[:, 0], data[:, 1:3], data[:, 3:]


def average_positions(ee_xy_mm: np.ndarray, readings_mT: np.ndarray,
                      tolerance_mm: float = 0.2, min_samples: int = 5) -> PositionAverages:
    """Group consecutive samples by array position and average each group.

    Parameters
    ----------
    ee_xy_mm
        Translation per sample, (T, 2) mm.
    readings_mT
        Readings per sample, (T, n) mT (nan = missing).
    tolerance_mm
        A sample further than this from its group's first sample starts a new group.
    min_samples
        Groups with fewer samples are moves, not positions, and are dropped.
    """
    groups: list[tuple[int, int]] = []
    start = 0
    for i in range(1, ee_xy_mm.shape[0] + 1):
        if i == ee_xy_mm.shape[0] or float(
                np.hypot(*(ee_xy_mm[i] - ee_xy_mm[start]))) > tolerance_mm:
            groups.append((start, i))
            start = i
    kept = [(a, b) for a, b in groups if b - a >= min_samples]
    n = readings_mT.shape[1]
    k = len(kept)
    ee = np.zeros((k, 2))
    mean = np.full((k, n), np.nan)
    sem = np.full((k, n), np.nan)
    counts = np.zeros(k, dtype=np.int64)
    for j, (a, b) in enumerate(kept):
        block = readings_mT[a:b]
        ee[j] = ee_xy_mm[a:b].mean(axis=0)
        finite = np.isfinite(block)
        c = finite.sum(axis=0)
        total = np.where(finite, block, 0.0).sum(axis=0)
        have = c > 0
        mean[j, have] = total[have] / c[have]
        two = c > 1
        dev = np.where(finite, block - np.where(have, mean[j], 0.0), 0.0)
        var = (dev * dev).sum(axis=0)
        sem[j, two] = np.sqrt(var[two] / (c[two] - 1) / c[two])
        counts[j] = b - a
    dropped = int(ee_xy_mm.shape[0] - counts.sum())
    return PositionAverages(ee, mean, sem, counts, dropped)


def write_calibration_csv(path: str | Path, t_s: np.ndarray, ee_xy_mm: np.ndarray,
                          readings_mT: np.ndarray, channel_names: Sequence[str]) -> None:
    """Write samples in the CAL.csv format (see the module docstring).

    Raises
    ------
    OSError
        When the file cannot be written.
    """
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["t_s", *EE_COLUMNS, *channel_names])
        for t, ee, row in zip(t_s, ee_xy_mm, readings_mT, strict=True):
            writer.writerow([f"{float(t):.4f}", f"{float(ee[0]):.4f}", f"{float(ee[1]):.4f}",
                             *(f"{float(v):.6f}" for v in row)])
