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
(``dB_rho/drho = -dB_z/dz - B_rho/rho``).

The eight cel values of a point share ``kc`` and reduce to three Carlson integrals
(see :mod:`function_blocks.magnetics.carlson`): ``K = R_F(0, kc^2, 1)``,
``R_J(0, kc^2, 1, gamma^2)`` for ``B_z`` and, after one Landen step, one ``R_D``
that gives both ``B_rho`` and the loop fields (``cel(kc, 1, c, s) = c I_c + s I_s``);
each is one scipy C ufunc call over both faces of all points, so an evaluation has
no Python-level loop and no convergence-dependent step count.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ellipkm1, elliprj

from function_blocks.magnetics.carlson import cel_p1_landen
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
        # Folded constants of the hot path: B0 a, 2 a Br / (2 pi), and the scales of the
        # (B_rho, B_z, dB_rho/dz, dB_z/dz) face differences, shape (4, 1).
        self._b0a = self._b0 * self._a
        self._loop2a = 2.0 * self._a * self._loop
        self._out_scale = np.array([[self._b0a], [self._b0a], [self._loop2a],
                                    [self._loop2a]])
        volume_mm3 = math.pi * self._a**2 * self.height_mm
        self.dipole_moment_mT_mm3 = br_mT * volume_mm3 / (4.0 * math.pi)

    # -- local frame -------------------------------------------------------------------

    def _moduli(self, rho: FloatArray, z: FloatArray) -> tuple[FloatArray, ...]:
        """Shared terms of both end faces, flat shape (2N,): bottom face then top face.

        Returns ``zeta, a + rho, a - rho, 1 / D+, 1 / D-, kc^2, m`` with ``m = 1 - kc^2``
        written as ``4 a rho / D+`` (exact near the axis, where ``1 - kc^2`` cancels).
        Flat same-shape arrays keep every ufunc call free of broadcasting.
        """
        a = self._a
        n = rho.shape[0]
        zeta = np.empty(2 * n)
        np.add(z, self._b, out=zeta[:n])
        np.subtract(z, self._b, out=zeta[n:])
        rho2 = np.concatenate((rho, rho))
        zeta2 = zeta * zeta
        a_plus = a + rho2
        a_minus = a - rho2
        d_plus = zeta2 + a_plus * a_plus
        # The rim edge is the only zero of D-; keep it finite there.
        d_minus = np.maximum(zeta2 + a_minus * a_minus, 1e-300)
        inv_d_plus = 1.0 / d_plus
        inv_d_minus = 1.0 / d_minus
        kc2 = d_minus * inv_d_plus
        m = (4.0 * a) * rho2 * inv_d_plus
        return zeta, a_plus, a_minus, inv_d_plus, inv_d_minus, kc2, m

    def _cel_z(self, a_plus: FloatArray, a_minus: FloatArray, kc2: FloatArray,
               k_first: FloatArray) -> FloatArray:
        """``cel(kc, gamma^2, 1, gamma) = K + (gamma - gamma^2) / 3 R_J``, shape (2N,)."""
        gamma = a_minus / a_plus
        gamma2 = gamma * gamma
        # gamma = 0 (rho = a): the principal value K, as Bulirsch's cel gives there.
        # R_J diverges at p = 0 (and scipy returns nan for p ~ 1e-300), so any finite
        # stand-in for p lets the zero weight remove the term.
        rj = elliprj(0.0, kc2, 1.0, np.where(gamma2 > 0.0, gamma2, 1.0))
        cel_z: FloatArray = k_first + ((gamma - gamma2) * (1.0 / 3.0)) * rj
        return cel_z

    def local_field(self, rho: FloatArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(B_rho, B_z) in mT, each shape (N,), at radius ``rho`` and height ``z`` (mm)."""
        zeta, a_plus, a_minus, inv_d_plus, _, kc2, m = self._moduli(rho, z)
        k_first = ellipkm1(kc2)
        cel_rho = cel_p1_landen(kc2, m, k_first)[0]
        cel_z = self._cel_z(a_plus, a_minus, kc2, k_first)
        n = rho.shape[0]
        inv_sq_plus = np.sqrt(inv_d_plus)
        t = inv_sq_plus * cel_rho
        b_rho = self._b0a * (t[:n] - t[n:])
        t = zeta * inv_sq_plus * cel_z
        b_z = (self._b0a / a_plus[:n]) * (t[:n] - t[n:])
        return b_rho, b_z

    def local_field_and_gradient(self, rho: FloatArray,
                                 z: FloatArray) -> tuple[FloatArray, ...]:
        """Field and gradient in cylindrical components, each shape (N,).

        Parameters
        ----------
        rho, z
            Radius and height in the magnet frame (mm), shape (N,).

        Returns
        -------
        (B_rho, B_z, B_rho / rho, dB_z/dz, dB_rho/dz)
            mT and mT/mm; ``B_rho / rho`` is finite on the axis. The remaining
            components are ``dB_z/drho = dB_rho/dz`` and
            ``dB_rho/drho = -dB_z/dz - B_rho/rho``.
        """
        zeta, a_plus, a_minus, inv_d_plus, inv_d_minus, kc2, m = self._moduli(rho, z)
        k_first = ellipkm1(kc2)
        cel_rho, i_c, i_s = cel_p1_landen(kc2, m, k_first)
        cel_z = self._cel_z(a_plus, a_minus, kc2, k_first)
        # End loops: cel(kc, 1, c, s) = c I_c + s I_s with the loop weights
        # c, s = 2a (a -+ rho) / D-+ (B_z) and 1 / D-, -1 / D+ (B_rho).
        i_c *= inv_d_minus
        i_s *= inv_d_plus
        n = rho.shape[0]
        inv_sq_plus = np.sqrt(inv_d_plus)
        # Face terms of the four outputs in one (4, 2N) array: one subtraction and
        # one scaling give all four bottom-minus-top differences.
        terms = np.empty((4, 2 * n))
        np.multiply(inv_sq_plus, cel_rho, out=terms[0])
        t = zeta * inv_sq_plus
        np.multiply(t, cel_z, out=terms[1])
        np.multiply(t, i_c - i_s, out=terms[2])
        np.multiply(a_minus, i_c, out=terms[3])
        i_s *= a_plus
        terms[3] += i_s
        terms[3] *= inv_sq_plus
        diff = terms[:, :n] - terms[:, n:]
        diff *= self._out_scale
        b_rho, b_z, dbrho_dz, dbz_dz = diff
        b_z /= a_plus[:n]
        near_axis = rho < _AXIS_RHO_REL * self._a
        if bool(near_axis.any()):
            safe_rho = np.where(near_axis, 1.0, rho)
            brho_over_rho = np.where(near_axis, -0.5 * dbz_dz, b_rho / safe_rho)
        else:
            brho_over_rho = b_rho / rho
        return b_rho, b_z, brho_over_rho, dbz_dz, dbrho_dz

    # -- array frame -------------------------------------------------------------------

    @staticmethod
    def _cylindrical(r_mm: FloatArray,
                     axis: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``rho`` (N,), ``z`` (N,) and the radial unit vector ``u`` (N, 3) of points.

        ``u = (r - z axis) / rho`` is set to 0 on the axis, where every term it
        multiplies vanishes (``B_rho = 0``, ``dB_rho/dz = 0``, and
        ``dB_rho/drho = B_rho/rho`` so the ``u u^T`` weight is 0).
        """
        z = r_mm @ axis
        perp = r_mm - z[:, None] * axis
        rho = np.sqrt(np.einsum("ij,ij->i", perp, perp))
        u = perp * (1.0 / np.maximum(rho, 1e-300))[:, None]
        return rho, z, u

    def field(self, r_mm: FloatArray, axis: FloatArray) -> FloatArray:
        """Flux density (mT), shape (N, 3), at ``r_mm`` (N, 3) from the centre."""
        axis = np.asarray(axis, dtype=np.float64)
        rho, z, u = self._cylindrical(r_mm, axis)
        b_rho, b_z = self.local_field(rho, z)
        out: FloatArray = b_rho[:, None] * u + b_z[:, None] * axis
        return out

    def field_and_gradient(self, r_mm: FloatArray,
                           axis: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Field (N, 3) mT and gradient ``dB_i/dr_j`` (N, 3, 3) mT/mm, exact.

        With ``u`` the radial and ``n`` the axial unit vector and ``q = B_rho / rho``
        (the azimuthal term ``q e_phi e_phi^T`` written as ``q (I - u u^T - n n^T)``),
        ``G = (A u + C n) u^T + (C u + D n) n^T + q I`` where
        ``A = dB_rho/drho - q``, ``C = dB_rho/dz``, ``D = dB_z/dz - q``: a few (N, 3)
        products and two outer products instead of building the local 3 x 3 and
        rotating it with two matrix products.
        """
        axis = np.asarray(axis, dtype=np.float64)
        rho, z, u = self._cylindrical(r_mm, axis)
        b_rho, b_z, q, dbz_dz, dbrho_dz = self.local_field_and_gradient(rho, z)
        field: FloatArray = b_rho[:, None] * u + b_z[:, None] * axis
        c = dbrho_dz[:, None]
        # dB_rho/drho - q = -dB_z/dz - 2 q (div B = 0).
        left = (-dbz_dz - 2.0 * q)[:, None] * u + c * axis
        right = c * u + (dbz_dz - q)[:, None] * axis
        grad: FloatArray = left[:, :, None] * u[:, None, :]
        grad += right[:, :, None] * axis
        grad.reshape(-1, 9)[:, ::4] += q[:, None]
        return field, grad
