"""Bulirsch's ``cel`` through Carlson's symmetric integrals (scipy ufuncs, no Python loop).

With ``y = kc^2`` and ``p > 0`` (Carlson 1995; DLMF 19.25.1 and 19.25.2)::

    cel(kc, p, c, s) = c R_F(0, y, 1) + (s - p c) / 3 R_J(0, y, 1, p)

and, for ``p = 1`` (``R_J(0, y, 1, 1) = R_D(0, y, 1)``), the two basis integrals

    I_s = int_0^{pi/2} sin^2 / Delta = R_D(0, y, 1) / 3 = (K - E) / m
    I_c = int_0^{pi/2} cos^2 / Delta = K - I_s

(``Delta = sqrt(cos^2 + y sin^2)``, ``m = 1 - y``), so that
``cel(kc, 1, c, s) = c I_c + s I_s``. Each is one scipy C ufunc call over a whole
batch: ``R_D`` and ``R_J`` are computed by Carlson's duplication, with all terms
positive, so they keep full relative accuracy where ``K - E`` would cancel (``m -> 0``,
i.e. near the magnet axis and far away).

``cel(kc, 1, 1, -1) = I_c - I_s`` itself is ``O(m)``; the difference of the two basis
integrals would lose ``log10(1/m)`` digits. One descending Landen step
(``k1 = (1 - kc) / (1 + kc)``; ``K = (1 + k1) K1``, ``E = (1 + kc) E1 - kc K``) turns it
into ``2E - (1 + kc^2) K = -2 (1 + kc)(K1 - E1)``, a product of positive factors, and
expresses ``I_s`` through the same transformed ``R_D`` (:func:`cel_p1_landen`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import elliprd, elliprf, elliprj

FloatArray = NDArray[np.float64]


def cel_carlson(kc: FloatArray, p: FloatArray, c: FloatArray, s: FloatArray) -> FloatArray:
    """Bulirsch's ``cel(kc, p, c, s)`` for ``p > 0`` from ``R_F`` and ``R_J``.

    Parameters
    ----------
    kc
        Complementary modulus, any shape, ``kc != 0`` (dimensionless).
    p
        Parameter of the third kind, ``p > 0``, broadcastable to ``kc``.
    c, s
        Weights of ``cos^2`` and ``sin^2`` in the numerator, broadcastable to ``kc``.

    Returns
    -------
    numpy.ndarray
        The integral, broadcast shape of the arguments.

    Notes
    -----
    The sum has a cancelling term when ``s - p c`` and ``c`` have opposite signs and
    the integral is small (e.g. ``cel(kc, 1, 1, -1)`` near ``kc = 1``); use
    :func:`cel_p1_landen` for that case.
    """
    y = np.square(kc)
    result: FloatArray = c * elliprf(0.0, y, 1.0) + (s - p * c) * (
        elliprj(0.0, y, 1.0, p) / 3.0)
    return result


def cel_p1_landen(kc2: FloatArray, m: FloatArray, k_first: FloatArray,
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``cel(kc, 1, 1, -1)`` and the basis ``(I_c, I_s)`` from one ``R_D`` call.

    With ``k1 = (1 - kc) / (1 + kc) = m / (1 + kc)^2`` and
    ``R1 = R_D(0, 1 - k1^2, 1) = R_D(0, 4 kc / (1 + kc)^2, 1)``, the Landen step gives
    ``K1 = K / (1 + k1)`` and ``I_s(m1) = R1 / 3``, hence::

        cel(kc, 1, 1, -1) = -(2/3) m / (1 + kc)^3 R1
        I_s = (K1 + k1 R1 / 3) / (1 + kc),    I_c = K - I_s

    all sums of positive terms (``I_c = K - I_s`` loses at most ``log(4 / kc)`` ulps
    near ``kc = 0``), so one ``R_D`` replaces both the difference ``I_c - I_s`` (which
    cancels as ``m -> 0``) and a second ``R_D(0, kc^2, 1)`` for ``I_s``.

    Parameters
    ----------
    kc2
        ``kc^2``, any shape, ``0 < kc2 <= 1``.
    m
        ``1 - kc^2``, same shape, computed by the caller without subtracting (for the
        cylinder, ``m = 4 a rho / D+``).
    k_first
        ``K = R_F(0, kc^2, 1)``, same shape.

    Returns
    -------
    (cel_cos2_minus_sin2, I_c, I_s)
        ``int (cos^2 - sin^2) / Delta`` (``<= 0``, exactly 0 where ``m = 0``),
        ``int cos^2 / Delta`` and ``int sin^2 / Delta`` over ``[0, pi/2]``, same shape.
        ``cel(kc, 1, c, s) = c I_c + s I_s``.
    """
    kc = np.sqrt(kc2)
    inv = 1.0 / (1.0 + kc)
    inv2 = inv * inv
    k1 = m * inv2
    r1_third = elliprd(0.0, (4.0 * kc) * inv2, 1.0) * (1.0 / 3.0)
    cel_rho: FloatArray = (-2.0 * inv) * k1 * r1_third
    i_s: FloatArray = (k_first / (1.0 + k1) + k1 * r1_third) * inv
    i_c: FloatArray = k_first - i_s
    return cel_rho, i_c, i_s
