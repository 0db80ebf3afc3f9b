"""Geometry of the Hall sensor array: positions, sensitivity axes and channel names."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class SensorArray:
    """Sensors in the array frame.

    Parameters
    ----------
    positions_mm
        Sensor centres (mm), shape (N, 3).
    axes
        Unit sensitivity axes, shape (N, 3), one reading per sensor; ``None`` for
        3-axis sensors that read (Bx, By, Bz) each (3N readings, sensor-major).
    names
        Channel names, N of them; default ``hes00`` .. in index order.

    Attributes
    ----------
    reading_axes
        Unit axis of each reading, shape (M, 3), M = N or 3N.
    reading_sensor
        Sensor index of each reading, shape (M,).
    """

    positions_mm: FloatArray
    axes: FloatArray | None = None
    names: tuple[str, ...] = ()
    reading_axes: FloatArray = field(init=False, repr=False)
    reading_sensor: IntArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions_mm, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
            raise ValueError(f"expected positions_mm of shape (N, 3), found {pos.shape}")
        n = pos.shape[0]
        object.__setattr__(self, "positions_mm", pos)
        if self.axes is None:
            reading_axes = np.tile(np.eye(3), (n, 1))
            reading_sensor = np.repeat(np.arange(n), 3)
        else:
            axes = np.asarray(self.axes, dtype=np.float64)
            if axes.shape != pos.shape:
                raise ValueError(f"expected axes of shape {pos.shape}, found {axes.shape}")
            norms = np.linalg.norm(axes, axis=1)
            if not np.all(norms > 1e-12):
                raise ValueError("expected non-zero sensitivity axes, found a zero row")
            axes = axes / norms[:, None]
            object.__setattr__(self, "axes", axes)
            reading_axes = axes
            reading_sensor = np.arange(n)
        object.__setattr__(self, "reading_axes", reading_axes)
        object.__setattr__(self, "reading_sensor", reading_sensor)
        if not self.names:
            width = max(2, len(str(n - 1)))
            object.__setattr__(self, "names", tuple(f"hes{i:0{width}d}" for i in range(n)))
        elif len(self.names) != n:
            raise ValueError(f"expected {n} channel names, found {len(self.names)}")

    @classmethod
    def grid(cls, rows: int = 5, cols: int = 5, pitch_mm: float = 8.0,
             three_axis: bool = False, z_mm: float = 0.0) -> SensorArray:
        """Rectangular grid centred on the array origin, sensors reading Bz.

        Sensor ``NN = cols * iy + ix`` sits at ``x = (ix - (cols-1)/2) * pitch_mm``,
        ``y = (iy - (rows-1)/2) * pitch_mm``, ``z = z_mm``; for 5 x 5 and 8 mm this is
        the paper's board (``hes00`` at (-16, -16, 0), ``hes24`` at (16, 16, 0)).

        Parameters
        ----------
        rows, cols
            Grid size (>= 1 each).
        pitch_mm
            Spacing (mm, > 0).
        three_axis
            Each sensor reads (Bx, By, Bz) instead of Bz only.
        z_mm
            Height of the sensing plane (mm).
        """
        if rows < 1 or cols < 1:
            raise ValueError(f"expected rows, cols >= 1, found {rows} x {cols}")
        if not pitch_mm > 0.0:
            raise ValueError(f"expected pitch_mm > 0, found {pitch_mm}")
        iy, ix = np.divmod(np.arange(rows * cols), cols)
        pos = np.column_stack([
            (ix - (cols - 1) / 2.0) * pitch_mm,
            (iy - (rows - 1) / 2.0) * pitch_mm,
            np.full(rows * cols, float(z_mm)),
        ])
        axes = None if three_axis else np.tile([0.0, 0.0, 1.0], (rows * cols, 1))
        return cls(pos, axes)

    @property
    def n_sensors(self) -> int:
        """Number of sensors N."""
        return int(self.positions_mm.shape[0])

    @property
    def n_readings(self) -> int:
        """Number of scalar readings M (N for single-axis, 3N for 3-axis sensors)."""
        return int(self.reading_axes.shape[0])

    @property
    def three_axis(self) -> bool:
        """True when each sensor reads all three components."""
        return self.axes is None
