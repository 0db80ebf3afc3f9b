"""Bulirsch's generalized complete elliptic integral ``cel``, vectorized.

.. math::

    \\mathrm{cel}(k_c, p, c, s) = \\int_0^{\\pi/2}
        \\frac{c\\cos^2\\varphi + s\\sin^2\\varphi}
             {(\\cos^2\\varphi + p\\sin^2\\varphi)\\sqrt{\\cos^2\\varphi + k_c^2\\sin^2\\varphi}}
        \\,d\\varphi

It gives K, E and the third-kind integral in one form (K = cel(kc, 1, 1, 1),
E = cel(kc, 1, 1, kc^2)) and, written as Bulirsch's AGM-like recursion, keeps its
relative accuracy where the complete integrals nearly cancel, which is what the
cylinder-magnet field needs near the magnet axis (Derby & Olbert 2010).

The recursion runs a fixed number of steps for every element (no data-dependent
branch inside the loop): the gap of the underlying arithmetic-geometric mean shrinks
quadratically, so :func:`cel_iterations` picks the count from the smallest ``kc``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

# Smallest kc (complementary modulus) and the step count that brings the relative
# error to rounding level (< 1e-15) for every kc >= that bound, measured against
# scipy.special.ellipkm1 (see tests/test_magnetics_elliptic.py); spare steps where the
# margin was thin.
_ITERATION_TABLE: tuple[tuple[float, int], ...] = (
    (0.3, 4),
    (0.05, 5),
    (1e-3, 6),
    (1e-6, 7),
    (1e-15, 9),
)
_ITERATIONS_FLOOR = 12


def cel_iterations(kc_min: float) -> int:
    """Number of recursion steps that make :func:`cel` converge for all ``kc >= kc_min``.

    Parameters
    ----------
    kc_min
        Smallest absolute complementary modulus in the batch (dimensionless).

    Returns
    -------
    int
        Step count for :func:`cel`.
    """
    for bound, steps in _ITERATION_TABLE:
        if kc_min >= bound:
            return steps
    return _ITERATIONS_FLOOR


def cel(
    kc: FloatArray,
    p: FloatArray,
    c: FloatArray,
    s: FloatArray,
    iterations: int | None = None,
) -> FloatArray:
    """Generalized complete elliptic integral, elementwise.

    Parameters
    ----------
    kc
        Complementary modulus, any shape, ``kc != 0`` (``|kc|`` is used).
    p
        Parameter of the third kind, same shape as ``kc`` (``p <= 0`` gives the Cauchy
        principal value).
    c, s
        Weights of ``cos^2`` and ``sin^2`` in the numerator, same shape as ``kc``.
    iterations
        Fixed recursion step count; ``None`` picks it from ``min(|kc|)`` with
        :func:`cel_iterations`.

    Returns
    -------
    numpy.ndarray
        The integral, same shape as ``kc``. ``kc == 0`` gives ``inf`` or ``nan``
        (the integral diverges there).
    """
    kc = np.asarray(kc, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    k = np.abs(kc)
    if iterations is None:
        iterations = cel_iterations(float(k.min()) if k.size else 1.0)
    positive = p > 0.0
    if bool(positive.all()):
        pp = np.sqrt(p)
        cc = c
        ss = s / pp
    else:
        # Bulirsch's transformation of p <= 0 to an equivalent positive parameter.
        p_neg = np.where(positive, 0.0, p)
        kc2 = k * k
        g = 1.0 - p_neg
        f = kc2 - p_neg
        q = (1.0 - kc2) * (s - c * p_neg)
        pp_neg = np.sqrt(f / g)
        cc_neg = (c - s) / g
        ss_neg = -q / (g * g * pp_neg) + cc_neg * pp_neg
        pp_pos = np.sqrt(np.where(positive, p, 1.0))
        pp = np.where(positive, pp_pos, pp_neg)
        cc = np.where(positive, c, cc_neg)
        ss = np.where(positive, s / pp_pos, ss_neg)
    em = np.ones_like(k)
    f = cc
    cc = cc + ss / pp
    g = k / pp
    ss = 2.0 * (ss + f * g)
    pp = g + pp
    em = k + em
    kk = k
    for _ in range(iterations):
        k = 2.0 * np.sqrt(kk)
        kk = k * em
        f = cc
        cc = cc + ss / pp
        g = kk / pp
        ss = 2.0 * (ss + f * g)
        pp = g + pp
        em = k + em
    result: FloatArray = (0.5 * math.pi) * (ss + cc * em) / (em * (em + pp))
    return result
