"""Geometry of the Hall sensor array on the end-effector."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HallArray:
    """A rectangular grid of single-axis (Bz) Hall sensors in the array plane z = 0.

    Channel ``NN = nx * iy + ix`` sits at ``x = (ix - (nx-1)/2) * pitch_mm``,
    ``y = (iy - (ny-1)/2) * pitch_mm`` (the capsule machine: a 5 x 5 array, 8 mm pitch).

    Attributes
    ----------
    nx, ny
        Sensors along x and y.
    pitch_mm
        Sensor spacing, mm.
    """

    nx: int = 5
    ny: int = 5
    pitch_mm: float = 8.0

    def __post_init__(self) -> None:
        if self.nx < 1 or self.ny < 1:
            raise ValueError(f"expected nx, ny >= 1, found {self.nx}, {self.ny}")
        if not self.pitch_mm > 0:
            raise ValueError(f"pitch_mm: expected > 0, found {self.pitch_mm}")

    @property
    def n_sensors(self) -> int:
        """Number of channels, nx * ny."""
        return self.nx * self.ny

    def positions_mm(self) -> np.ndarray:
        """Sensor positions in the array frame, shape (n_sensors, 3), mm."""
        iy, ix = np.divmod(np.arange(self.n_sensors), self.nx)
        out = np.zeros((self.n_sensors, 3))
        out[:, 0] = (ix - (self.nx - 1) / 2.0) * self.pitch_mm
        out[:, 1] = (iy - (self.ny - 1) / 2.0) * self.pitch_mm
        return out
