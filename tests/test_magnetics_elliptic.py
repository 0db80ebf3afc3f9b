"""Bulirsch cel against scipy's complete elliptic integrals, and the Carlson forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipe, ellipk, ellipkm1, elliprj

from function_blocks.magnetics.carlson import cel_carlson, cel_p1_landen
from function_blocks.magnetics.elliptic import cel, cel_iterations


@pytest.mark.parametrize("kc", [1.0, 0.9, 0.5, 0.3, 0.1, 0.01, 1e-3, 1e-5, 1e-8, 1e-12])
def test_first_kind_matches_scipy(kc: float) -> None:
    k = np.array([kc])
    one = np.ones(1)
    got = cel(k, one, one, one)[0]
    assert got == pytest.approx(float(ellipkm1(kc**2)), rel=1e-14)


@pytest.mark.parametrize("kc", [0.95, 0.6, 0.2, 0.05])
def test_second_kind_matches_scipy(kc: float) -> None:
    k = np.array([kc])
    one = np.ones(1)
    got = cel(k, one, one, k * k)[0]
    assert got == pytest.approx(float(ellipe(1.0 - kc**2)), rel=1e-13)


@pytest.mark.parametrize(("kc", "p"), [(0.5, 0.3), (0.2, 2.0), (0.8, 1e-4), (0.4, 0.9)])
def test_third_kind_matches_carlson(kc: float, p: float) -> None:
    # Pi(n, m) = K + n/3 R_J(0, 1-m, 1, 1-n) with n = 1 - p, m = 1 - kc^2.
    n = 1.0 - p
    m = 1.0 - kc**2
    expected = float(ellipk(m) + n / 3.0 * elliprj(0.0, 1.0 - m, 1.0, 1.0 - n))
    got = cel(np.array([kc]), np.array([p]), np.ones(1), np.ones(1))[0]
    assert got == pytest.approx(expected, rel=1e-12)


def test_vectorized_mixed_signs_of_p() -> None:
    kc = np.array([0.5, 0.5, 0.5])
    p = np.array([0.3, 0.0, -0.5])
    c = np.ones(3)
    s = np.array([0.2, 0.0, 0.7])
    got = cel(kc, p, c, s)
    for i in range(3):
        alone = cel(kc[i:i + 1], p[i:i + 1], c[i:i + 1], s[i:i + 1])[0]
        assert got[i] == pytest.approx(alone, rel=1e-14)
    assert np.all(np.isfinite(got))
    # p = 0, s = 0: integral of cos^2 / (cos^2 sqrt(...)) = K(m).
    assert got[1] == pytest.approx(float(ellipk(0.75)), rel=1e-13)


def test_iteration_count_is_enough_and_monotonic() -> None:
    kcs = np.logspace(-14, 0, 60)
    one = np.ones_like(kcs)
    reference = cel(kcs, one, one, one, iterations=40)
    fixed = cel(kcs, one, one, one, iterations=cel_iterations(float(kcs.min())))
    np.testing.assert_allclose(fixed, reference, rtol=1e-14)
    assert cel_iterations(0.9) <= cel_iterations(1e-3) <= cel_iterations(1e-13)


def test_carlson_form_matches_bulirsch_on_random_arguments() -> None:
    rng = np.random.default_rng(3)
    kc = 10.0 ** rng.uniform(-6.0, 0.0, 300)
    p = 10.0 ** rng.uniform(-4.0, 1.0, 300)
    c = rng.uniform(0.1, 2.0, 300)
    s = rng.uniform(0.1, 2.0, 300)
    np.testing.assert_allclose(cel_carlson(kc, p, c, s), cel(kc, p, c, s), rtol=1e-13)


def test_landen_p1_integrals_match_bulirsch() -> None:
    kc = np.concatenate([np.logspace(-8, -0.01, 80), [0.3, 0.9, 0.999]])
    kc2 = kc * kc
    m = 1.0 - kc2
    one, zero = np.ones_like(kc), np.zeros_like(kc)
    cel_rho, i_c, i_s = cel_p1_landen(kc2, m, ellipkm1(kc2))
    np.testing.assert_allclose(i_c, cel(kc, one, one, zero), rtol=1e-14)
    np.testing.assert_allclose(i_s, cel(kc, one, zero, one), rtol=1e-14)
    np.testing.assert_allclose(cel_rho, cel(kc, one, one, -one), rtol=1e-13)


def test_landen_cos2_minus_sin2_keeps_relative_accuracy_as_m_vanishes() -> None:
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    for m in (1e-3, 1e-7, 1e-12, 1e-16):
        kc2 = np.array([1.0 - m])   # rounded, as the caller's kc^2 would be
        got = cel_p1_landen(kc2, np.array([m]), ellipkm1(kc2))[0][0]
        mm = mpmath.mpf(m)
        ref = mpmath.quad(lambda t, mm=mm: mpmath.cos(2 * t) / mpmath.sqrt(
            1 - mm * mpmath.sin(t) ** 2), [0, mpmath.pi / 2])
        assert got == pytest.approx(float(ref), rel=1e-13)
    on_axis = cel_p1_landen(np.ones(1), np.zeros(1), ellipkm1(np.ones(1)))
    assert on_axis[0][0] == 0.0
    assert on_axis[1][0] == pytest.approx(np.pi / 4, rel=1e-15)
    assert on_axis[2][0] == pytest.approx(np.pi / 4, rel=1e-15)
