"""Array positions of the self-calibration pattern: a square grid around a centre."""

from __future__ import annotations

import numpy as np

from function_blocks.magnetics.field_model import FloatArray


def grid_pattern(centre_xy_mm: tuple[float, float] | FloatArray, half_width_mm: float,
                 points_per_side: int) -> FloatArray:
    """Serpentine square grid of array positions, (points_per_side**2, 2) mm.

    Rows are visited alternately left-to-right and right-to-left, so that each move is
    one grid step and the whole pattern is one short path.

    Parameters
    ----------
    centre_xy_mm
        Centre of the pattern in the bed plane (normally above the magnet), (2,) mm.
    half_width_mm
        Half side of the square, mm (> 0).
    points_per_side
        Positions per row and per column (>= 2).

    Raises
    ------
    ValueError
        For a non-positive half width or fewer than 2 points per side.
    """
    if not half_width_mm > 0.0:
        raise ValueError(f"half_width_mm: expected > 0, found {half_width_mm}")
    if points_per_side < 2:
        raise ValueError(f"points_per_side: expected >= 2, found {points_per_side}")
    c = np.asarray(centre_xy_mm, dtype=np.float64).reshape(2)
    steps = np.linspace(-half_width_mm, half_width_mm, points_per_side)
    rows: list[tuple[float, float]] = []
    for j, dy in enumerate(steps):
        xs = steps if j % 2 == 0 else steps[::-1]
        rows.extend((float(c[0] + dx), float(c[1] + dy)) for dx in xs)
    out: FloatArray = np.array(rows)
    return out
