"""LowPass block: DC gain, -3 dB point, Butterworth magnitude, no transient, sosfilt match."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from function_blocks.filters.lowpass import FilterKind, LowPass, design_sos
from function_blocks.filters.sos_bank import SosBank
from runtime.faults import Fault, Severity
from runtime.function_block import CycleContext

DT_S = 0.01
FS_HZ = 1.0 / DT_S


def make(n: int = 3, **params: object) -> LowPass:
    return LowPass("lp", params=dict(params), shapes={"x": (n,), "y": (n,), "valid": (n,)})


def run(block: LowPass, x: np.ndarray, valid: np.ndarray | None = None,
        faults: list[Fault] | None = None) -> np.ndarray:
    """Feed x (T, n) one row per cycle; return the outputs (T, n)."""
    sink: list[Fault] = faults if faults is not None else []
    out = np.zeros_like(x)
    for k in range(x.shape[0]):
        block.x[...] = x[k]
        if valid is not None:
            block.valid[...] = valid[k]
        else:
            block.valid[...] = True
        block.call(CycleContext(now_s=k * DT_S, dt_s=DT_S, cycle=k, report=sink.append))
        out[k] = block.y
    return out


def steady_gain(block: LowPass, f_hz: float, n_periods: int = 30) -> float:
    """Amplitude ratio at f_hz after the transient, from a sine input."""
    t = np.arange(int(n_periods * FS_HZ / f_hz) + 400) * DT_S
    x = np.sin(2 * np.pi * f_hz * t)[:, None] * np.ones(3)
    y = run(block, x)
    tail = y[-int(10 * FS_HZ / f_hz):, 0]
    # Fit a sinusoid at f to the tail: amplitude by least squares.
    tt = t[-tail.size:]
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * tt), np.cos(2 * np.pi * f_hz * tt)])
    coef, *_ = np.linalg.lstsq(basis, tail, rcond=None)
    return float(np.hypot(*coef))


@pytest.mark.parametrize("kind", ["first_order", "butterworth"])
def test_dc_gain_is_one_and_no_start_transient(kind: str) -> None:
    block = make(kind=kind, cutoff_hz=2.0, order=4)
    x = np.tile([1.5, -20.0, 0.25], (200, 1))
    y = run(block, x)
    np.testing.assert_allclose(y[0], x[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y, x, rtol=1e-10, atol=1e-10)


def test_first_order_is_minus_3db_at_cutoff() -> None:
    block = make(kind="first_order", cutoff_hz=5.0)
    g = steady_gain(block, 5.0)
    assert g == pytest.approx(1 / np.sqrt(2), rel=2e-3)


@pytest.mark.parametrize("order", [2, 3, 4])
def test_butterworth_magnitude(order: int) -> None:
    fc = 4.0
    for f in (1.0, 4.0, 10.0):
        block = make(kind="butterworth", cutoff_hz=fc, order=order)
        # Analog prototype at the prewarped frequency: what bilinear Butterworth gives.
        wa = np.tan(np.pi * f / FS_HZ) / np.tan(np.pi * fc / FS_HZ)
        expected = 1 / np.sqrt(1 + wa ** (2 * order))
        assert steady_gain(block, f) == pytest.approx(expected, rel=3e-3, abs=1e-4)


@pytest.mark.parametrize("kind,order", [("first_order", 1), ("butterworth", 4),
                                        ("butterworth", 5)])
def test_matches_scipy_sosfilt_on_long_signal(kind: str, order: int) -> None:
    rng = np.random.default_rng(7)
    x = rng.normal(size=(3000, 3)).cumsum(axis=0) + 5.0
    block = make(kind=kind, cutoff_hz=3.0, order=order)
    y = run(block, x)
    sos = design_sos(FilterKind(kind), 3.0, order, FS_HZ)
    zi = signal.sosfilt_zi(sos)[:, :, None] * x[0][None, None, :]
    ref, _ = signal.sosfilt(sos, x, axis=0, zi=zi)
    np.testing.assert_allclose(y, ref, rtol=1e-9, atol=1e-9)


def test_invalid_channel_holds_output_and_state() -> None:
    block = make(kind="butterworth", cutoff_hz=2.0, order=2)
    x = np.zeros((100, 3))
    x[50:] = 1.0
    valid = np.ones((100, 3), dtype=bool)
    valid[40:80, 1] = False
    x[60, 2] = np.nan  # a non-finite sample is treated as invalid
    y = run(block, x, valid)
    assert np.all(y[40:80, 1] == y[39, 1])
    assert y[60, 2] == y[59, 2]
    assert np.all(np.isfinite(y))
    # After recovery the held channel continues from its held state: it rises smoothly.
    assert 0.0 < y[80, 1] < 1.0
    assert y[99, 0] == pytest.approx(1.0, abs=0.05)


def test_channel_invalid_at_start_initializes_on_first_valid_sample() -> None:
    block = make(kind="butterworth", cutoff_hz=1.0, order=3)
    x = np.full((20, 3), 7.0)
    valid = np.ones((20, 3), dtype=bool)
    valid[:5, 0] = False
    y = run(block, x, valid)
    np.testing.assert_allclose(y[5:, 0], 7.0, rtol=1e-12)


def test_cutoff_change_redesigns_without_jump() -> None:
    block = make(kind="butterworth", cutoff_hz=5.0, order=2)
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 3))
    run(block, x[:100])
    y_before = block.y.copy()
    block.set_param("cutoff_hz", 1.0)
    y_after = run(block, np.tile(y_before, (1, 1)))
    np.testing.assert_allclose(y_after[0], y_before, rtol=1e-10)
    assert block._design_key is not None and block._design_key[1] == 1.0


def test_cutoff_above_nyquist_refused_from_hmi_and_kept() -> None:
    block = make(kind="butterworth", cutoff_hz=5.0)
    run(block, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="Nyquist"):
        block.set_param("cutoff_hz", 80.0)
    assert block.cutoff_hz == 5.0


def test_bad_kind_rejected_at_build() -> None:
    with pytest.raises(ValueError, match="found 'bessel'"):
        make(kind="bessel")


def test_cutoff_above_nyquist_at_first_call_faults_once_and_passes_through() -> None:
    block = make(kind="first_order", cutoff_hz=60.0)
    faults: list[Fault] = []
    x = np.arange(30.0).reshape(10, 3)
    y = run(block, x, faults=faults)
    np.testing.assert_array_equal(y, x)
    assert [f.code for f in faults] == ["lowpass_design"]
    assert faults[0].severity is Severity.ERROR


def test_dt_change_redesigns() -> None:
    block = make(kind="first_order", cutoff_hz=2.0)
    block.x[...] = 1.0
    block.call(CycleContext(dt_s=0.01))
    key1 = block._design_key
    block.call(CycleContext(dt_s=0.02))
    assert key1 is not None and block._design_key is not None
    assert block._design_key[3] == pytest.approx(50.0) and key1[3] == pytest.approx(100.0)
    np.testing.assert_allclose(block.y, 1.0)


def test_sos_bank_rejects_bad_shape() -> None:
    with pytest.raises(ValueError, match=r"found \(2, 5\)"):
        SosBank(np.zeros((2, 5)), 3)
