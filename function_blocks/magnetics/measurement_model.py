"""Predicted sensor readings of a magnet pose and their Jacobian, in one model call."""

from __future__ import annotations

import numpy as np

from function_blocks.magnetics.cross_product import cross_rows
from function_blocks.magnetics.field_model import FieldModel, FloatArray
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray

N_PARAMS_MAX = 6
"""Solver parameters: x, y, z (mm), two tangent-plane rotations (rad), moment scale."""


class MeasurementModel:
    """Readings ``h = scale * a_i . B(p_i - c; axis)`` of a sensor array.

    The Jacobian comes from one vectorized field-and-gradient call: with ``B`` and
    ``G = dB/dr`` at ``r_i = p_i - c``, ``dh/dc = -a^T G`` and, for a rotation ``w``
    of the magnet about its centre, ``dh = a . (w x B - G (w x r))``, i.e.
    ``dh/dw = B x a - r x (G^T a)``. The tangent columns use ``w_k = axis x t_k``
    (turning the axis toward ``t_k``), see :meth:`Pose.moved`.

    Parameters
    ----------
    model
        Field model.
    array
        Sensor geometry.
    """

    def __init__(self, model: FieldModel, array: SensorArray) -> None:
        self.model = model
        self.array = array
        m = array.n_readings
        self._r = np.empty((array.n_sensors, 3))
        self._jacobian = np.empty((m, N_PARAMS_MAX))
        self._axes = array.reading_axes
        self._sensor = array.reading_sensor
        self._cross_b = np.empty((m, 3))
        self._cross_r = np.empty((m, 3))
        self._w = np.empty((3, 2))
        # Bz-only arrays (the paper's board) skip the projection onto reading axes.
        self._z_only = (not array.three_axis) and bool(
            np.all(array.reading_axes == np.array([0.0, 0.0, 1.0])))

    def predict(self, pose: Pose, scale: float = 1.0) -> FloatArray:
        """Readings (mT), shape (M,), of a magnet at ``pose`` with moment ``scale``."""
        np.subtract(self.array.positions_mm, pose.position_mm, out=self._r)
        field = self.model.field(self._r, pose.axis)
        if self.array.three_axis:
            out: FloatArray = scale * field.reshape(-1)
            return out
        pred: FloatArray = scale * np.einsum("mi,mi->m", self._axes, field)
        return pred

    def evaluate(self, pose: Pose, scale: float = 1.0) -> tuple[FloatArray, FloatArray]:
        """Readings and Jacobian at a pose.

        Parameters
        ----------
        pose
            Linearization point.
        scale
            Moment scale (1 = the model's nominal remanence).

        Returns
        -------
        (readings_mT, jacobian)
            Shape (M,) and (M, 6): columns d/dx, d/dy, d/dz (mT/mm), d/du1, d/du2
            (mT/rad, tangent basis of ``pose``) and d/dscale (mT). The Jacobian is an
            internal buffer, overwritten by the next call.
        """
        np.subtract(self.array.positions_mm, pose.position_mm, out=self._r)
        field, grad = self.model.field_and_gradient(self._r, pose.axis)
        jac = self._jacobian
        if self.array.three_axis:
            readings = field.reshape(-1)
            g = grad.reshape(-1, 3)
            b = field[self._sensor]
            r = self._r[self._sensor]
        elif self._z_only:
            readings = field[:, 2]
            g = grad[:, 2, :]
            b = field
            r = self._r
        else:
            readings = np.einsum("mi,mi->m", self._axes, field)
            g = np.einsum("mi,mij->mj", self._axes, grad)
            b = field
            r = self._r
        if self._z_only:
            # B x z = (By, -Bx, 0) without a general cross product.
            dh_dw = np.negative(cross_rows(r, g, self._cross_r), out=self._cross_b)
            dh_dw[:, 0] += b[:, 1]
            dh_dw[:, 1] -= b[:, 0]
        else:
            dh_dw = cross_rows(b, self._axes, self._cross_b)
            dh_dw -= cross_rows(r, g, self._cross_r)
        # Right-handed frame (t1, t2, axis): axis x t1 = t2 and axis x t2 = -t1.
        basis = pose.tangent_basis()
        self._w[:, 0] = basis[1]
        np.negative(basis[0], out=self._w[:, 1])
        np.negative(g, out=jac[:, 0:3])
        np.matmul(dh_dw, self._w, out=jac[:, 3:5])
        jac[:, 5] = readings
        if scale != 1.0:
            jac[:, 0:5] *= scale
        out: FloatArray = readings * scale
        return out, jac
