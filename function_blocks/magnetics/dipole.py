"""Point-dipole field model of the paper (Eq. 5-6), with its analytic gradient."""

from __future__ import annotations

import math

import numpy as np

from function_blocks.magnetics.field_model import FieldModel, FloatArray


class DipoleModel(FieldModel):
    """Field of a point dipole with the moment of a cylinder magnet.

    ``B = B_T (3 (m.r) r / r^5 - m / r^3)`` with ``B_T = mu0 |m| / (4 pi)`` and
    ``|m| = Br V / mu0`` (Eq. 5), so ``B_T = Br V / (4 pi)``.

    Parameters
    ----------
    remanence_T
        Remanence Br (T).
    diameter_mm, height_mm
        Cylinder size (mm), which sets the volume V.
    """

    name = "dipole"

    def __init__(self, remanence_T: float = 1.32, diameter_mm: float = 20.0,
                 height_mm: float = 10.0) -> None:
        if not (diameter_mm > 0.0 and height_mm > 0.0):
            raise ValueError(
                f"expected diameter_mm, height_mm > 0, found {diameter_mm}, {height_mm}")
        self.remanence_T = float(remanence_T)
        self.diameter_mm = float(diameter_mm)
        self.height_mm = float(height_mm)
        volume_mm3 = math.pi * (0.5 * diameter_mm) ** 2 * height_mm
        self.dipole_moment_mT_mm3 = 1000.0 * self.remanence_T * volume_mm3 / (4.0 * math.pi)

    def field(self, r_mm: FloatArray, axis: FloatArray) -> FloatArray:
        """Dipole flux density (mT), shape (N, 3), at ``r_mm`` (N, 3) from the centre."""
        r2 = np.einsum("ni,ni->n", r_mm, r_mm)
        inv_r2 = 1.0 / r2
        inv_r3 = inv_r2 * np.sqrt(inv_r2)
        mr = r_mm @ axis
        out: FloatArray = (self.dipole_moment_mT_mm3 * inv_r3)[:, None] * (
            (3.0 * mr * inv_r2)[:, None] * r_mm - axis[None, :])
        return out

    def field_and_gradient(self, r_mm: FloatArray,
                           axis: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Dipole field (N, 3) mT and gradient (N, 3, 3) mT/mm.

        ``dB_i/dr_j = 3 B_T (m_j r_i + m_i r_j + (m.r) delta_ij) / r^5
        - 15 B_T (m.r) r_i r_j / r^7``.
        """
        r2 = np.einsum("ni,ni->n", r_mm, r_mm)
        inv_r2 = 1.0 / r2
        scale3 = self.dipole_moment_mT_mm3 * inv_r2 * np.sqrt(inv_r2)
        mr = r_mm @ axis
        field: FloatArray = scale3[:, None] * ((3.0 * mr * inv_r2)[:, None] * r_mm - axis)
        scale5 = 3.0 * scale3 * inv_r2
        rm = r_mm[:, :, None] * axis[None, None, :]
        grad: FloatArray = rm + rm.transpose(0, 2, 1)
        grad -= (5.0 * mr * inv_r2)[:, None, None] * (r_mm[:, :, None] * r_mm[:, None, :])
        grad[:, 0, 0] += mr
        grad[:, 1, 1] += mr
        grad[:, 2, 2] += mr
        grad *= scale5[:, None, None]
        return field, grad

    def field_and_projected_gradient(
            self, r_mm: FloatArray, axis: FloatArray,
            sensor_axes: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Dipole field (N, 3) mT and ``s^T G`` (N, 3) mT/mm, without G itself.

        Contracting the gradient of :meth:`field_and_gradient` with ``s``:
        ``s^T G = 3 B_T ((s.r) m + (s.m) r + (m.r) s) / r^5
        - 15 B_T (m.r) (s.r) r / r^7``.
        """
        r2 = np.einsum("ni,ni->n", r_mm, r_mm)
        inv_r2 = 1.0 / r2
        scale3 = self.dipole_moment_mT_mm3 * inv_r2 * np.sqrt(inv_r2)
        mr = r_mm @ axis
        field: FloatArray = scale3[:, None] * ((3.0 * mr * inv_r2)[:, None] * r_mm - axis)
        scale5 = 3.0 * scale3 * inv_r2
        if sensor_axes.ndim == 1:
            sr = r_mm @ sensor_axes
            sm: FloatArray | float = float(axis @ sensor_axes)
        else:
            sr = np.einsum("ni,ni->n", r_mm, sensor_axes)
            sm = sensor_axes @ axis
        projected: FloatArray = (sm - 5.0 * mr * sr * inv_r2)[:, None] * r_mm
        projected += sr[:, None] * axis
        projected += mr[:, None] * sensor_axes
        projected *= scale5[:, None]
        return field, projected
