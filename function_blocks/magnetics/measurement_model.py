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
        n = array.n_sensors
        self._r = np.empty((n, 3))
        self._jacobian = np.empty((m, N_PARAMS_MAX))
        self._axes = array.reading_axes
        self._sensor = array.reading_sensor
        self._cross_b = np.empty((m, 3))
        self._cross_r = np.empty((m, 3))
        self._w = np.empty((3, 2))
        # Single-axis arrays whose sensors all share one axis (the paper's Bz board):
        # the readings and the five pose columns of the Jacobian are linear in the
        # products r_i g_j, B and g, so one (N, 15) @ (15, 5) product gives all five
        # columns (see _evaluate_common_axis) instead of two cross products and a
        # projection, each a handful of small numpy calls.
        axes = array.reading_axes
        self._common_axis: FloatArray | None = None
        if not array.three_axis and bool(np.all(axes == axes[0])):
            self._common_axis = axes[0].copy()
            self._products = np.empty((n, 15))
            # (N, 3, 3) view of the r_i g_j columns, so that the outer product is
            # written in place.
            self._outer = self._products[:, 0:9].reshape(n, 3, 3)
            assert np.shares_memory(self._outer, self._products)
            self._coefficients = np.zeros((15, 5))
            self._coefficients[12:15, 0:3] = -np.eye(3)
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
        if self._common_axis is not None:
            return self._evaluate_common_axis(pose, scale, self._common_axis)
        if self.array.three_axis:
            field, grad = self.model.field_and_gradient(self._r, pose.axis)
            readings = field.reshape(-1)
            g = grad.reshape(-1, 3)
            b = field[self._sensor]
            r = self._r[self._sensor]
        else:
            field, g = self.model.field_and_projected_gradient(self._r, pose.axis,
                                                               self._axes)
            readings = np.einsum("mi,mi->m", self._axes, field)
            b = field
            r = self._r
        jac = self._jacobian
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

    def _evaluate_common_axis(self, pose: Pose, scale: float,
                              s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`evaluate` for single-axis sensors sharing the axis ``s`` (3,).

        With ``g = s^T G``, ``dh/dc = -g`` and, for a rotation ``w``,
        ``dh/dw . w = B . (s x w) - sum_ij r_i g_j eps_ijk w_k`` (the triple product
        ``(r x g) . w``): every pose column is a fixed linear map of
        ``[r_i g_j, B, g]``, whose (15, 5) coefficients depend on the pose only.
        """
        r = self._r
        field, g = self.model.field_and_projected_gradient(r, pose.axis, s)
        readings = field[:, 2] if self._z_only else field @ s
        products = self._products
        np.multiply(r[:, :, None], g[:, None, :], out=self._outer)
        products[:, 9:12] = field
        products[:, 12:15] = g
        # Rotation columns: w_1 = t2, w_2 = -t1 (axis x t1 = t2, axis x t2 = -t1 in
        # the right-handed frame (t1, t2, axis)).
        t1, t2 = pose.tangent_basis().tolist()
        s0, s1, s2 = s.tolist()
        coef = self._coefficients
        col = []
        for w0, w1, w2 in (t2, (-t1[0], -t1[1], -t1[2])):
            # -eps_ijk w_k, row-major (i, j), then s x w.
            col.append((0.0, -w2, w1, w2, 0.0, -w0, -w1, w0, 0.0,
                        s1 * w2 - s2 * w1, s2 * w0 - s0 * w2, s0 * w1 - s1 * w0))
        coef[0:12, 3:5] = np.array(col).T
        jac = self._jacobian
        np.matmul(products, coef, out=jac[:, 0:5])
        jac[:, 5] = readings
        if scale != 1.0:
            jac[:, 0:5] *= scale
        out: FloatArray = readings * scale
        return out, jac
