"""RunningStats: accuracy against exact percentiles, exports, robustness, thread reads."""

from __future__ import annotations

import math
import threading
import tracemalloc

import numpy as np
import pytest

from runtime.stats import RunningStats, exact_percentile, exact_percentiles, summarize


def lognormal_ms(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.lognormal(mean=math.log(2.0), sigma=0.4, size=n)


def test_empty_stats_are_zero_and_never_raise() -> None:
    s = RunningStats()
    d = s.as_dict()
    assert d == {"count": 0, "last": 0.0, "min": 0.0, "mean": 0.0, "max": 0.0,
                 "p50": 0.0, "p99": 0.0}
    assert s.percentile(99) == 0.0
    h = s.histogram()
    assert len(h["edges_ms"]) == len(h["counts"]) + 1  # type: ignore[arg-type]


def test_summary_matches_exact_values() -> None:
    data = lognormal_ms(20000)
    s = RunningStats()
    s.extend(data.tolist())
    d = s.as_dict()
    assert d["count"] == 20000
    assert d["min"] == round(float(data.min()), 3)
    assert d["max"] == round(float(data.max()), 3)
    assert d["last"] == round(float(data[-1]), 3)
    assert d["mean"] == pytest.approx(float(data.mean()), abs=1e-3)
    for key, p in (("p50", 50.0), ("p99", 99.0)):
        exact = float(np.percentile(data, p))
        assert d[key] == pytest.approx(exact, rel=0.015), key


def test_percentiles_of_a_constant_stream_are_exact() -> None:
    s = RunningStats()
    for _ in range(100):
        s.add(1.234)
    assert s.percentile(50) == pytest.approx(1.234)
    assert s.percentile(99) == pytest.approx(1.234)


def test_small_counts_stay_within_min_max() -> None:
    s = RunningStats()
    s.add(3.0)
    s.add(5.0)
    assert 3.0 <= s.percentile(50) <= 5.0
    assert s.percentile(0) == 3.0
    assert s.percentile(100) == 5.0


def test_as_dict_rounds_to_microseconds() -> None:
    s = RunningStats()
    s.add(1.23456789)
    d = s.as_dict()
    assert d["last"] == 1.235
    assert d["p99"] == 1.235


def test_underflow_overflow_and_non_finite() -> None:
    s = RunningStats(lo_ms=0.01, hi_ms=100.0, bins_per_decade=10)
    for v in (0.0, -1.0, 0.005, 500.0, float("nan"), float("inf"), 1.0):
        s.add(v)
    assert s.count == 5
    assert s.rejected == 2
    h = s.histogram()
    assert h["underflow"] == 3
    assert h["overflow"] == 1
    assert sum(h["counts"]) == 1  # type: ignore[arg-type]
    assert s.as_dict()["min"] == -1.0
    assert s.as_dict()["max"] == 500.0
    assert s.percentile(99) <= 500.0


def test_histogram_bins_hold_their_samples() -> None:
    s = RunningStats(lo_ms=0.1, hi_ms=10.0, bins_per_decade=20)
    values = [0.1, 0.5, 1.0, 1.0000001, 9.99, 2.5]
    for v in values:
        s.add(v)
    h = s.histogram()
    edges, counts = h["edges_ms"], h["counts"]
    assert len(edges) == 41 and len(counts) == 40  # type: ignore[arg-type]
    for v in values:
        i = int(np.searchsorted(edges, v, side="right")) - 1
        assert counts[i] >= 1, v  # type: ignore[index]
    t = s.histogram(trim=True)
    assert t["edges_ms"][0] <= 0.1 < t["edges_ms"][1]  # type: ignore[index]
    assert sum(t["counts"]) == len(values)  # type: ignore[arg-type]


def test_add_allocates_nothing_that_stays() -> None:
    s = RunningStats()
    values = lognormal_ms(5000).tolist()
    s.extend(values)  # warm up: every bin's int object already exists
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for v in values:
        s.add(v)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(st.size_diff for st in after.compare_to(before, "filename"))
    assert grown < 20_000


def test_reading_from_another_thread_never_raises() -> None:
    s = RunningStats()
    errors: list[BaseException] = []
    stop = threading.Event()

    def reader() -> None:
        try:
            while not stop.is_set():
                d = s.as_dict()
                assert set(d) == {"count", "last", "min", "mean", "max", "p50", "p99"}
                s.histogram()
        except BaseException as err:
            errors.append(err)

    t = threading.Thread(target=reader)
    t.start()
    try:
        for v in lognormal_ms(30000).tolist():
            s.add(v)
    finally:
        stop.set()
        t.join()
    assert errors == []
    assert s.count == 30000


def test_reset_forgets_samples() -> None:
    s = RunningStats()
    s.add(4.0)
    s.reset()
    assert s.as_dict()["count"] == 0
    assert sum(s.histogram()["counts"]) == 0  # type: ignore[arg-type]


def test_bad_layout_is_refused() -> None:
    with pytest.raises(ValueError, match="lo_ms"):
        RunningStats(lo_ms=1.0, hi_ms=0.5)
    with pytest.raises(ValueError, match="bins_per_decade"):
        RunningStats(bins_per_decade=0)


def test_exact_percentiles_match_numpy() -> None:
    data = lognormal_ms(1001, seed=7)
    for p in (0.0, 1.0, 50.0, 99.0, 99.9, 100.0):
        assert exact_percentile(data, p) == pytest.approx(float(np.percentile(data, p)))
    assert exact_percentiles([1.0, 2.0, 3.0, 4.0], [50, 75]) == [2.5, 3.25]


def test_exact_percentile_ignores_non_finite_and_checks_input() -> None:
    assert exact_percentile([1.0, float("nan"), 3.0], 50) == 2.0
    with pytest.raises(ValueError, match="at least one finite"):
        exact_percentile([], 50)
    with pytest.raises(ValueError, match=r"\[0, 100\]"):
        exact_percentile([1.0], 101)


def test_summarize_has_the_running_keys() -> None:
    d = summarize([2.0, 1.0, 4.0, 3.0])
    assert d == {"count": 4, "last": 3.0, "min": 1.0, "mean": 2.5, "max": 4.0,
                 "p50": 2.5, "p99": 3.97}


def test_a_trimmed_histogram_without_samples_keeps_its_shape() -> None:
    # The HMI's status of a PLC before its first cycle: one edge more than bins.
    for trim in (False, True):
        h = RunningStats(lo_ms=0.1, hi_ms=10.0, bins_per_decade=20).histogram(trim=trim)
        assert len(h["edges_ms"]) == len(h["counts"]) + 1  # type: ignore[arg-type]
    s = RunningStats(lo_ms=0.1, hi_ms=10.0)
    s.add(50.0)  # only an overflow: no bin inside is occupied
    h = s.histogram(trim=True)
    assert len(h["edges_ms"]) == len(h["counts"]) + 1 and h["overflow"] == 1  # type: ignore[arg-type]
