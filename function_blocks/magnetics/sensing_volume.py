"""The box in the array frame where the magnet is searched and believed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from function_blocks.magnetics.field_model import FloatArray


@dataclass(frozen=True)
class SensingVolume:
    """Axis-aligned box of admissible magnet centres (mm, array frame).

    Attributes
    ----------
    x_min_mm, x_max_mm, y_min_mm, y_max_mm, z_min_mm, z_max_mm
        Bounds (mm), min < max each.
    """

    x_min_mm: float = -50.0
    x_max_mm: float = 50.0
    y_min_mm: float = -50.0
    y_max_mm: float = 50.0
    z_min_mm: float = 20.0
    z_max_mm: float = 100.0

    def __post_init__(self) -> None:
        for axis in ("x", "y", "z"):
            lo = getattr(self, f"{axis}_min_mm")
            hi = getattr(self, f"{axis}_max_mm")
            if not lo < hi:
                raise ValueError(f"expected {axis}_min_mm < {axis}_max_mm, found {lo} >= {hi}")

    def contains(self, position_mm: FloatArray, margin_mm: float = 0.0) -> bool:
        """True when a centre (mm, shape (3,)) lies in the box grown by ``margin_mm``."""
        x, y, z = (float(v) for v in position_mm)
        m = margin_mm
        return bool(
            self.x_min_mm - m <= x <= self.x_max_mm + m
            and self.y_min_mm - m <= y <= self.y_max_mm + m
            and self.z_min_mm - m <= z <= self.z_max_mm + m
        )

    def grid(self, step_mm: float) -> FloatArray:
        """Candidate centres covering the box with spacing <= ``step_mm``, shape (K, 3)."""
        if not step_mm > 0.0:
            raise ValueError(f"expected step_mm > 0, found {step_mm}")
        axes = []
        for lo, hi in ((self.x_min_mm, self.x_max_mm), (self.y_min_mm, self.y_max_mm),
                       (self.z_min_mm, self.z_max_mm)):
            n = max(2, int(np.ceil((hi - lo) / step_mm)) + 1)
            axes.append(np.linspace(lo, hi, n))
        gx, gy, gz = np.meshgrid(*axes, indexing="ij")
        out: FloatArray = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
        return out
