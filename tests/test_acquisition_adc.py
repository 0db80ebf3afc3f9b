"""AdcToField: scaling, calibration, validity, faults once per event, baseline capture."""

from __future__ import annotations

import numpy as np
import pytest

from function_blocks.acquisition.adc import AdcToField
from runtime.faults import Fault, Severity
from runtime.function_block import CycleContext
from runtime.process_image import Quality

N = 25
SCALE = 40.0 / 32767


def make(**params: object) -> AdcToField:
    ports = ("counts", "field_mT", "valid", "baseline_in_use_mT")
    shapes: dict[str, tuple[int, ...]] = {p: (N,) for p in ports}
    return AdcToField("adc", params=dict(params), shapes=shapes)


class Runner:
    def __init__(self, block: AdcToField) -> None:
        self.block = block
        self.faults: list[Fault] = []
        self.cycle = 0

    def step(self, counts: np.ndarray | int, quality: Quality = Quality.GOOD,
             capture: bool = False) -> None:
        self.block.counts[...] = counts
        self.block.input_qualities["counts"] = quality
        self.block.capture_baseline = capture
        ctx = CycleContext(now_s=self.cycle * 0.01, dt_s=0.01, cycle=self.cycle,
                           report=self.faults.append)
        self.block.call(ctx)
        self.cycle += 1

    def codes(self) -> list[str]:
        return [f.code for f in self.faults]


def test_scaling_gain_offset_and_baseline() -> None:
    gain = np.linspace(0.9, 1.1, N)
    offset = np.linspace(-0.1, 0.1, N)
    base = np.full(N, 0.02)
    block = make(gain=gain.tolist(), offset_mT=offset.tolist(), baseline_mT=base.tolist())
    r = Runner(block)
    counts = np.arange(N) * 1000 - 12000
    r.step(counts)
    expected = gain * (counts * SCALE - offset) - base
    np.testing.assert_allclose(block.field_mT, expected, rtol=1e-12)
    assert block.valid.all() and block.bad_channels == 0 and block.ok
    assert block.baseline_ready and not block.baseline_busy
    np.testing.assert_allclose(block.baseline_in_use_mT, base)
    assert r.faults == []


def test_scalar_params_broadcast_and_full_scale_params() -> None:
    block = make(gain=2.0, full_scale_mT=10.0, full_scale_counts=1000)
    r = Runner(block)
    r.step(np.full(N, 500))
    np.testing.assert_allclose(block.field_mT, 10.0)
    assert not block.baseline_ready  # no saved baseline given


def test_wrong_length_param_rejected_with_shapes() -> None:
    with pytest.raises(ValueError, match=r"gain: expected shape \(25,\), found \(24,\)"):
        make(gain=[1.0] * 24)


def test_param_checks_say_what_arrived() -> None:
    with pytest.raises(ValueError, match="found 'abc'"):
        make(offset_mT="abc")
    with pytest.raises(ValueError, match="finite"):
        make(gain=[1.0, float("nan")] + [1.0] * 23)


def test_set_param_wrong_length_keeps_previous() -> None:
    block = make(gain=1.5)
    with pytest.raises(ValueError, match="found"):
        block.set_param("gain", [1.0, 2.0])
    assert block.gain == 1.5
    block.set_param("offset_mT", [0.5] * N)
    r = Runner(block)
    r.step(np.zeros(N, dtype=np.int32))
    np.testing.assert_allclose(block.field_mT, -0.75)


def test_saturated_channel_invalid_warning_once_then_rearmed() -> None:
    block = make(saturation_margin_counts=10)
    r = Runner(block)
    good = np.full(N, 1000)
    r.step(good)
    held = block.field_mT[3]
    sat = good.copy()
    sat[3] = 32760
    for _ in range(5):
        r.step(sat)
    assert not block.valid[3] and block.valid.sum() == N - 1
    assert block.bad_channels == 1 and block.ok
    assert block.field_mT[3] == held  # invalid channels hold their last value
    assert r.codes() == ["adc_channel_invalid"]
    assert r.faults[0].severity is Severity.WARNING and "hes03" in r.faults[0].message
    r.step(good)
    assert block.valid.all()
    sat[3] = -32768
    r.step(sat)
    assert r.codes() == ["adc_channel_invalid"] * 2


def test_out_of_range_count_invalid() -> None:
    block = make()
    r = Runner(block)
    c = np.zeros(N, dtype=np.int64)
    c[7] = 70000  # a DINT beyond int16 full scale: wrong register map
    r.step(c)
    assert not block.valid[7] and block.bad_channels == 1


def test_too_many_bad_channels_is_error_once() -> None:
    block = make(max_bad_channels=2)
    r = Runner(block)
    c = np.zeros(N, dtype=np.int32)
    c[:3] = 32767
    for _ in range(4):
        r.step(c)
    assert block.bad_channels == 3 and not block.ok
    assert r.codes() == ["adc_too_many_bad"]
    assert r.faults[0].severity is Severity.ERROR
    r.step(np.zeros(N, dtype=np.int32))
    assert block.ok
    r.step(c)
    assert r.codes() == ["adc_too_many_bad"] * 2


def test_bad_quality_all_invalid_error_once_stale_holds() -> None:
    block = make()
    r = Runner(block)
    r.step(np.full(N, 2000))
    before = block.field_mT.copy()
    r.step(np.full(N, 9999), Quality.STALE)
    assert block.input_stale and block.valid.all()
    np.testing.assert_array_equal(block.field_mT, before)
    assert r.faults == []
    for _ in range(3):
        r.step(np.full(N, 9999), Quality.BAD)
    assert not block.valid.any() and block.bad_channels == N and not block.ok
    assert not block.input_stale
    assert r.codes() == ["adc_input_bad"]
    r.step(np.full(N, 2000))
    assert block.valid.all() and block.ok
    r.step(np.full(N, 2000), Quality.BAD)
    assert r.codes() == ["adc_input_bad"] * 2


def test_baseline_capture_averages_and_is_subtracted() -> None:
    block = make(baseline_samples=50)
    r = Runner(block)
    rng = np.random.default_rng(3)
    bg_counts = rng.integers(-80, 80, size=N)
    r.step(bg_counts)
    assert not block.baseline_ready
    samples = []
    for k in range(60):
        c = bg_counts + rng.integers(-5, 6, size=N)
        if k < 50:
            samples.append(c)
        r.step(c, capture=True)  # held high: only the rising edge counts
        if k < 49:
            assert block.baseline_busy and not block.baseline_ready
    assert not block.baseline_busy and block.baseline_ready
    expected = np.mean(samples, axis=0) * SCALE
    np.testing.assert_allclose(block.baseline_in_use_mT, expected, rtol=1e-12)
    r.step(bg_counts + 1000)
    np.testing.assert_allclose(block.field_mT, (bg_counts + 1000) * SCALE - expected,
                               rtol=1e-9)


def test_baseline_capture_skips_invalid_and_stale_samples() -> None:
    block = make(baseline_samples=4, baseline_mT=[0.5] * N)
    r = Runner(block)
    c = np.full(N, 100)
    sat = c.copy()
    sat[0] = 32767
    r.step(sat, capture=True)
    r.step(sat, Quality.STALE)
    r.step(sat)
    r.step(sat)
    assert block.baseline_busy
    r.step(sat)
    assert not block.baseline_busy
    assert "adc_baseline_incomplete" in r.codes()
    assert block.baseline_in_use_mT[0] == 0.5  # no valid sample: previous baseline kept
    np.testing.assert_allclose(block.baseline_in_use_mT[1:], 100 * SCALE)


def test_unwired_block_learns_channel_count_at_first_call() -> None:
    block = AdcToField("adc")
    block.counts = np.array([100, 200, 32767], dtype=np.int32)
    block.call(CycleContext())
    assert block.field_mT.shape == (3,)
    assert block.valid.tolist() == [True, True, False]
