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
from scipy.special import ellipkm1, elliprd, elliprj

from function_blocks.magnetics.carlson import cel_p1_landen
from function_blocks.magnetics.field_model import FieldModel, FloatArray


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
        # The first row also carries the -2/3 of cel(kc, 1, 1, -1) (see _local_terms).
        self._out_scale = np.array([[-2.0 / 3.0 * self._b0a], [self._b0a],
                                    [self._loop2a], [self._loop2a]])
        self._four_a = 4.0 * self._a
        self._face_offset = np.array([[self._b], [-self._b]])
        self._plus_minus = np.array([[1.0], [-1.0]])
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

    def _local_terms(self, rho: FloatArray, z: FloatArray) -> FloatArray:
        """``(B_rho / rho, B_z, dB_rho/dz, dB_z/dz)`` as rows of one (4, N) array.

        Same closed form as :meth:`local_field`, laid out to keep the number of numpy
        calls low (each costs ~0.3 us at these sizes, far more than its arithmetic):
        quantities that see the same operation share one array, e.g. ``D+`` and
        ``D-`` of both faces are one (2, 2, N) array inverted by one call. The face
        axis is the leading 2 (bottom ``zeta = z + b``, top ``zeta = z - b``).

        ``B_rho / rho`` comes without a division by ``rho``: ``cel(kc, 1, 1, -1)``
        carries the factor ``m = rho (4 a / D+)``, so the Landen form is divided by
        ``rho`` analytically and the quotient is exact on and near the axis.
        """
        zeta = z + self._face_offset                      # (2, N)
        a_pm = self._a + self._plus_minus * rho           # (2, N): a + rho, a - rho
        # (2, 2, N): [D+, D-] x [bottom, top].
        dd = (zeta * zeta) + (a_pm * a_pm)[:, None, :]
        # The rim edge is the only zero of D-; keep it finite there (D+ >= a^2 is
        # untouched, and flooring the whole array is one call without a view).
        np.maximum(dd, 1e-300, out=dd)
        inv_dd = 1.0 / dd
        inv_d_plus = inv_dd[0]
        kc2 = dd[1] * inv_d_plus
        k_first = ellipkm1(kc2)
        # Landen step of :func:`cel_p1_landen`, with k1 = rho * k1_rho.
        kc = np.sqrt(kc2)
        inv = 1.0 / (1.0 + kc)
        inv2 = inv * inv
        r1 = elliprd(0.0, kc * (4.0 * inv2), 1.0)
        k1r1_rho = (self._four_a * inv_d_plus) * inv2
        k1 = k1r1_rho * rho
        k1r1_rho *= r1
        # [I_s, I_c] of both faces in one (2, 2, N) array, so that one product with
        # [1/D+, 1/D-] applies both loop weights.
        isc = np.empty_like(dd)
        i_s = isc[0]
        np.add(1.0, k1, out=i_s)
        np.divide(k_first, i_s, out=i_s)
        k1 *= r1
        k1 *= 1.0 / 3.0
        i_s += k1
        i_s *= inv
        np.subtract(k_first, i_s, out=isc[1])
        # B_z: cel(kc, gamma^2, 1, gamma) = K + (gamma - gamma^2) / 3 R_J. gamma = 0
        # (rho = a): the principal value K, as Bulirsch's cel gives there; R_J diverges
        # at p = 0 (scipy returns nan for p ~ 1e-300), so any finite stand-in for p
        # lets the zero weight remove the term.
        gamma = a_pm[1] / a_pm[0]
        gamma2 = gamma * gamma
        rj = elliprj(0.0, kc2, 1.0, np.where(gamma2 > 0.0, gamma2, 1.0))
        rj *= (gamma - gamma2) * (1.0 / 3.0)
        rj += k_first
        isc *= inv_dd
        inv_sq_plus = np.sqrt(inv_d_plus)
        t = zeta * inv_sq_plus
        terms = np.empty((4, 2, rho.shape[0]))
        np.multiply(inv_sq_plus, inv, out=terms[0])
        terms[0] *= k1r1_rho
        np.multiply(t, rj, out=terms[1])
        np.subtract(isc[1], isc[0], out=terms[2])
        terms[2] *= t
        # End loops, B_z: (a - rho) I_c / D- + (a + rho) I_s / D+.
        isc *= a_pm[:, None, :]
        np.add(isc[0], isc[1], out=terms[3])
        terms[3] *= inv_sq_plus
        diff = terms[:, 0] - terms[:, 1]
        diff *= self._out_scale
        diff[1] /= a_pm[0]
        return diff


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
        q, b_z, c_rz, dbz_dz = self._local_terms(rho, z)
        field: FloatArray = (q * rho)[:, None] * u + b_z[:, None] * axis
        c = c_rz[:, None]
        # dB_rho/drho - q = -dB_z/dz - 2 q (div B = 0).
        left = (-dbz_dz - 2.0 * q)[:, None] * u + c * axis
        right = c * u + (dbz_dz - q)[:, None] * axis
        grad: FloatArray = left[:, :, None] * u[:, None, :]
        grad += right[:, :, None] * axis
        grad.reshape(-1, 9)[:, ::4] += q[:, None]
        return field, grad

    def field_and_projected_gradient(
            self, r_mm: FloatArray, axis: FloatArray,
            sensor_axes: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Field (N, 3) mT and ``s^T G`` (N, 3) mT/mm, without the (N, 3, 3) gradient.

        With ``G`` as in :meth:`field_and_gradient`,
        ``s^T G = (A s.u + C s.n) u + (C s.u + D s.n) n + q s``: a handful of (N,)
        products replace the two outer products and the projection.
        """
        axis = np.asarray(axis, dtype=np.float64)
        rho, z, u = self._cylindrical(r_mm, axis)
        q, b_z, c_rz, dbz_dz = self._local_terms(rho, z)
        field: FloatArray = (q * rho)[:, None] * u
        field += b_z[:, None] * axis
        if sensor_axes.ndim == 1:
            s_u = u @ sensor_axes
            s_n: FloatArray | float = float(axis @ sensor_axes)
        else:
            s_u = np.einsum("ni,ni->n", u, sensor_axes)
            s_n = sensor_axes @ axis
        # A = dB_rho/drho - q = -dB_z/dz - 2 q (div B = 0), D = dB_z/dz - q.
        coef_u = (-dbz_dz - 2.0 * q) * s_u
        coef_u += c_rz * s_n
        coef_n = (dbz_dz - q) * s_n
        coef_n += c_rz * s_u
        projected: FloatArray = coef_u[:, None] * u
        projected += coef_n[:, None] * axis
        projected += q[:, None] * sensor_axes
        return field, projected
