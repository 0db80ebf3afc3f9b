"""The field the estimated pose explains: what the HMI draws beside the measured one.

Run in a slow task (100 ms): it costs one model evaluation, which the 10 ms capsule
cycle need not pay, and an operator compares the two heatmaps by eye.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from function_blocks.magnetics.magnet_array_block import MagnetArrayBlock
from function_blocks.magnetics.pose import axis_from_angles
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType


class FittedField(MagnetArrayBlock):
    """Bz (mT) at each sensor of the array for the pose given, shape (rows * cols,)."""

    x_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet centre x, array frame")
    y_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet centre y, array frame")
    z_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet centre z, array frame")
    theta_deg = Input[float](IecType.LREAL, unit="deg", doc="axis polar angle")
    phi_deg = Input[float](IecType.LREAL, unit="deg", doc="axis azimuth")
    ok = Input[bool](IecType.BOOL, doc="the pose is valid")

    fitted_mT = Output[Any](IecType.LREAL, shape=None, unit="mT", doc="model Bz per sensor")


    def setup(self) -> None:
        """Build the model and the array; size the output."""
        self._model = self.field_model()
        self._array = self.sensor_array()
        n = self._array.n_sensors
        if np.shape(self.fitted_mT) != (n,):
            self.fitted_mT = np.zeros(n)

    def on_param_changed(self, key: str) -> None:
        """Rebuild the model."""
        self.setup()

    def call(self, ctx: CycleContext) -> None:
        """One model evaluation at the given pose; NaN while the pose is not valid."""
        pose = (self.x_mm, self.y_mm, self.z_mm, self.theta_deg, self.phi_deg)
        if not self.ok or not all(math.isfinite(v) for v in pose):
            self.fitted_mT[:] = np.nan
            return
        centre = np.array(pose[:3], dtype=np.float64)
        axis = axis_from_angles(self.theta_deg, self.phi_deg)
        b = self._model.field(self._array.positions_mm - centre, axis)
        self.fitted_mT[:] = b[:, 2]
