"""Exact field of an axially magnetized cylinder at a fixed set of sensors (magpylib).

The twin needs Bz at 25 points every 10 ms for a magnet of arbitrary pose. The cylinder
is rotationally symmetric about its axis, so the points are expressed in the magnet's
own cylindrical coordinates and magpylib's core closed form (Derby 2010) gives
(B_rho, B_phi, B_z) in one vectorized call; the result is rotated back to the array's z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from magpylib.core import magnet_cylinder_axial_Bfield


@dataclass(frozen=True)
class CylinderMagnet:
    """An axially magnetized cylinder permanent magnet.

    Attributes
    ----------
    diameter_mm, height_mm
        Dimensions, mm.
    remanence_T
        Remanent flux density (polarization) along the axis, T.
    """

    diameter_mm: float = 20.0
    height_mm: float = 10.0
    remanence_T: float = 1.32

    def __post_init__(self) -> None:
        if not (self.diameter_mm > 0 and self.height_mm > 0):
            raise ValueError(
                f"expected positive diameter_mm and height_mm, found "
                f"{self.diameter_mm}, {self.height_mm}"
            )


def axis_from_angles(theta_deg: float, phi_deg: float) -> np.ndarray:
    """Unit magnetization axis (sin t cos p, sin t sin p, cos t), shape (3,)."""
    t = np.radians(theta_deg)
    p = np.radians(phi_deg)
    return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


class CylinderBzField:
    """Bz (mT, along the array z axis) of one cylinder magnet at fixed sensor points.

    Parameters
    ----------
    magnet
        The magnet.
    sensors_mm
        Sensor positions in the array frame, shape (n, 3), mm.
    """

    def __init__(self, magnet: CylinderMagnet, sensors_mm: np.ndarray) -> None:
        sensors = np.asarray(sensors_mm, dtype=np.float64)
        if sensors.ndim != 2 or sensors.shape[1] != 3:
            raise ValueError(f"sensors_mm: expected shape (n, 3), found {sensors.shape}")
        self.magnet = magnet
        self.sensors_mm = sensors.copy()
        n = sensors.shape[0]
        self._radius_mm = magnet.diameter_mm / 2.0
        self._z0 = np.full(n, magnet.height_mm / 2.0 / self._radius_mm)
        self._rel = np.zeros((n, 3))
        self._local = np.zeros((n, 3))
        self._rho = np.zeros(n)
        self._zl = np.zeros(n)
        self._scale_mT = magnet.remanence_T * 1000.0

    def bz_mT(self, magnet_mm: np.ndarray, theta_deg: float, phi_deg: float,
              out: np.ndarray | None = None) -> np.ndarray:
        """Bz at every sensor for a magnet centred at ``magnet_mm`` (array frame).

        Parameters
        ----------
        magnet_mm
            Magnet centre in the array frame, shape (3,), mm.
        theta_deg, phi_deg
            Axis angles (Eq. 4): theta from +z, phi from +x, degrees.
        out
            Optional output array, shape (n,).

        Returns
        -------
        np.ndarray
            Shape (n,), mT.
        """
        t = np.radians(theta_deg)
        p = np.radians(phi_deg)
        st, ct, sp, cp = np.sin(t), np.cos(t), np.sin(p), np.cos(p)
        # Orthonormal magnet frame: e3 is the magnetization axis.
        rot = np.array([[ct * cp, -sp, st * cp],
                        [ct * sp, cp, st * sp],
                        [-st, 0.0, ct]])
        np.subtract(self.sensors_mm, magnet_mm, out=self._rel)
        np.matmul(self._rel, rot, out=self._local)
        loc = self._local
        np.hypot(loc[:, 0], loc[:, 1], out=self._rho)
        inv_r = 1.0 / self._radius_mm
        b = np.asarray(magnet_cylinder_axial_Bfield(
            self._z0, self._rho * inv_r, loc[:, 2] * inv_r
        ))
        b_rho, b_ax = b[0], b[2]
        rho = self._rho
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_a = np.where(rho > 0.0, loc[:, 0] / rho, 0.0)
            sin_a = np.where(rho > 0.0, loc[:, 1] / rho, 0.0)
        # Global z of the local field vector: row 2 of rot dotted with (Bx, By, Bz)_local.
        bz = rot[2, 0] * (b_rho * cos_a) + rot[2, 1] * (b_rho * sin_a) + rot[2, 2] * b_ax
        if out is None:
            return np.asarray(bz * self._scale_mT)
        np.multiply(bz, self._scale_mT, out=out)
        return out
