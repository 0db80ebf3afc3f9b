"""Exact field of an axially magnetized cylinder (Derby & Olbert 2010) and its gradient.

In the magnet frame (axis along z', centre at the origin), with radius ``a``, half
height ``b``, ``z+- = z -+ ... `` written as ``zeta = z + b`` (bottom face) and
``zeta = z - b`` (top face)::

    D+ = zeta^2 + (a + rho)^2,  D- = zeta^2 + (a - rho)^2,  kc = sqrt(D- / D+)
    alpha = a / sqrt(D+),  beta = zeta / sqrt(D+),  gamma = (a - rho) / (a + rho)
    B_rho = B0 [alpha cel(kc, 1, 1, -1)]_{zeta=z-b}^{zeta=z+b}
    B_z   = B0 a / (a + rho) [beta cel(kc, gamma^2, 1, gamma)]_{zeta=z-b}^{zeta=z+b}

with ``B0 = Br / pi`` (the magnet is an ideal solenoid of surface current
``K = Br / mu0``). The gradient uses the same equivalence: ``dB/dz`` is ``mu0 K`` times
the difference of the fields of the two end current loops, each in closed form with
cel (no 1/rho and no cancellation near the axis), and the two other components follow
from ``curl B = 0`` (``dB_rho/dz = dB_z/drho``) and ``div B = 0``
(``dB_rho/drho = -dB_z/dz - B_rho/rho``). All eight cel values of a point share two
moduli and go through one vectorized cel call.
"""

from __future__ import annotations

import math

import numpy as np

from function_blocks.magnetics.axis_frame import axis_frame
from function_blocks.magnetics.elliptic import cel
from function_blocks.magnetics.field_model import FieldModel, FloatArray

# Below this rho/a, B_rho/rho is replaced by its on-axis limit -dBz/dz / 2; the
# error of that limit is O((rho/a)^2), far below the rounding of the division.
_AXIS_RHO_REL = 1e-7


class CylinderModel(FieldModel):
    """Exact field of a homogeneous, axially magnetized cylinder.

    Parameters
    ----------
    remanence_T
        Remanence (polarization) Br (T).
    diameter_mm, height_mm
        Cylinder size (mm).

    Notes
    -----
    Valid everywhere outside the magnet and inside it (B, not H); the rim edges
    (``rho = a``, ``z = +-b``) are singular and are not evaluated meaningfully.
    """

    name = "cylinder"

    def __init__(self, remanence_T: float = 1.32, diameter_mm: float = 20.0,
                 height_mm: float = 10.0) -> None:
        if not (diameter_mm > 0.0 and height_mm > 0.0):
            raise ValueError(
                f"expected diameter_mm, height_mm > 0, found {diameter_mm}, {height_mm}")
        self.remanence_T = float(remanence_T)
        self.diameter_mm = float(diameter_mm)
        self.height_mm = float(height_mm)
        self._a = 0.5 * self.diameter_mm
        self._b = 0.5 * self.height_mm
        br_mT = 1000.0 * self.remanence_T
        self._b0 = br_mT / math.pi
        self._loop = br_mT / (2.0 * math.pi)
        volume_mm3 = math.pi * self._a**2 * self.height_mm
        self.dipole_moment_mT_mm3 = br_mT * volume_mm3 / (4.0 * math.pi)

    # -- local frame -------------------------------------------------------------------

    def _moduli(self, rho: FloatArray, z: FloatArray) -> tuple[FloatArray, ...]:
        """Shared terms for both end faces; face arrays have shape (2, N)."""
        a = self._a
        zeta = np.stack([z + self._b, z - self._b])
        zeta2 = zeta * zeta
        a_plus = a + rho
        a_minus = a - rho
        d_plus = zeta2 + a_plus * a_plus
        # The rim edge is the only zero of D-; keep it finite there.
        d_minus = np.maximum(zeta2 + a_minus * a_minus, 1e-300)
        inv_sq_plus = 1.0 / np.sqrt(d_plus)
        kc = np.sqrt(d_minus / d_plus)
        return zeta, a_plus, a_minus, d_plus, d_minus, inv_sq_plus, kc

    def local_field(self, rho: FloatArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(B_rho, B_z) in mT, each shape (N,), at radius ``rho`` and height ``z`` (mm)."""
        zeta, a_plus, a_minus, _, _, inv_sq_plus, kc = self._moduli(rho, z)
        gamma = np.broadcast_to(a_minus / a_plus, kc.shape)
        ones = np.ones_like(kc)
        values = cel(np.concatenate([kc, kc]),
                     np.concatenate([ones, gamma * gamma]),
                     np.concatenate([ones, ones]),
                     np.concatenate([-ones, gamma]))
        alpha = self._a * inv_sq_plus
        beta = zeta * inv_sq_plus
        t_rho = alpha * values[0:2]
        t_z = beta * values[2:4]
        b_rho = self._b0 * (t_rho[0] - t_rho[1])
        b_z = self._b0 * self._a / a_plus * (t_z[0] - t_z[1])
        return b_rho, b_z

    def local_field_and_gradient(self, rho: FloatArray,
                                 z: FloatArray) -> tuple[FloatArray, ...]:
        """Field and gradient in cylindrical components, each shape (N,).

        Returns
        -------
        (B_rho, B_z, B_rho / rho, dB_z/dz, dB_rho/dz)
            mT and mT/mm; ``B_rho / rho`` is finite on the axis. The remaining
            components are ``dB_z/drho = dB_rho/dz`` and
            ``dB_rho/drho = -dB_z/dz - B_rho/rho``.
        """
        a = self._a
        zeta, a_plus, a_minus, d_plus, d_minus, inv_sq_plus, kc = self._moduli(rho, z)
        gamma = np.broadcast_to(a_minus / a_plus, kc.shape)
        ones = np.ones_like(kc)
        inv_d_plus = 1.0 / d_plus
        inv_d_minus = 1.0 / d_minus
        # Rows: cylinder B_rho, cylinder B_z, loop B_z, loop B_rho (each x two faces).
        values = cel(
            np.concatenate([kc, kc, kc, kc]),
            np.concatenate([ones, gamma * gamma, ones, ones]),
            np.concatenate([ones, ones, (2.0 * a) * a_minus * inv_d_minus, inv_d_minus]),
            np.concatenate([-ones, gamma, (2.0 * a) * a_plus * inv_d_plus, -inv_d_plus]),
        )
        alpha = a * inv_sq_plus
        beta = zeta * inv_sq_plus
        t = alpha * values[0:2]
        b_rho = self._b0 * (t[0] - t[1])
        t = beta * values[2:4]
        b_z = self._b0 * a / a_plus * (t[0] - t[1])
        t = inv_sq_plus * values[4:6]
        dbz_dz = self._loop * (t[0] - t[1])
        t = (zeta * inv_sq_plus) * values[6:8]
        dbrho_dz = (2.0 * a * self._loop) * (t[0] - t[1])
        near_axis = rho < _AXIS_RHO_REL * a
        safe_rho = np.where(near_axis, 1.0, rho)
        brho_over_rho = np.where(near_axis, -0.5 * dbz_dz, b_rho / safe_rho)
        return b_rho, b_z, brho_over_rho, dbz_dz, dbrho_dz

    # -- array frame -------------------------------------------------------------------

    def field(self, r_mm: FloatArray, axis: FloatArray) -> FloatArray:
        """Flux density (mT), shape (N, 3), at ``r_mm`` (N, 3) from the centre."""
        frame = axis_frame(axis)
        local = r_mm @ frame
        rho = np.hypot(local[:, 0], local[:, 1])
        b_rho, b_z = self.local_field(rho, local[:, 2])
        cos_p, sin_p = _azimuth(local, rho)
        b_local = np.column_stack([b_rho * cos_p, b_rho * sin_p, b_z])
        out: FloatArray = b_local @ frame.T
        return out

    def field_and_gradient(self, r_mm: FloatArray,
                           axis: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Field (N, 3) mT and gradient ``dB_i/dr_j`` (N, 3, 3) mT/mm, exact."""
        frame = axis_frame(axis)
        local = r_mm @ frame
        rho = np.hypot(local[:, 0], local[:, 1])
        b_rho, b_z, brho_over_rho, dbz_dz, dbrho_dz = self.local_field_and_gradient(
            rho, local[:, 2])
        cos_p, sin_p = _azimuth(local, rho)
        b_local = np.column_stack([b_rho * cos_p, b_rho * sin_p, b_z])
        dbrho_drho = -dbz_dz - brho_over_rho
        n = rho.shape[0]
        g = np.empty((n, 3, 3))
        g[:, 0, 0] = dbrho_drho * cos_p * cos_p + brho_over_rho * sin_p * sin_p
        g[:, 1, 1] = dbrho_drho * sin_p * sin_p + brho_over_rho * cos_p * cos_p
        g[:, 2, 2] = dbz_dz
        g[:, 0, 1] = g[:, 1, 0] = (dbrho_drho - brho_over_rho) * cos_p * sin_p
        g[:, 0, 2] = g[:, 2, 0] = dbrho_dz * cos_p
        g[:, 1, 2] = g[:, 2, 1] = dbrho_dz * sin_p
        field: FloatArray = b_local @ frame.T
        grad: FloatArray = frame @ g @ frame.T
        return field, grad


def _azimuth(local: FloatArray, rho: FloatArray) -> tuple[FloatArray, FloatArray]:
    """cos and sin of the azimuth in the magnet frame; (1, 0) on the axis."""
    on_axis = rho == 0.0
    safe = np.where(on_axis, 1.0, rho)
    cos_p = np.where(on_axis, 1.0, local[:, 0] / safe)
    sin_p = np.where(on_axis, 0.0, local[:, 1] / safe)
    return cos_p, sin_p
