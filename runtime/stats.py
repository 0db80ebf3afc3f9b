"""Execution statistics of a cyclic task: a running summary of durations in ms.

:class:`RunningStats` is fed once per cycle by the cycle thread and read at any time by
another thread (HMI, report). Each sample costs O(1): a few float compares, one
``math.log10`` and one list-item increment, with no container allocation and no numpy
call. Percentiles come from a fixed histogram with log-spaced bins (100 per decade
by default, so a bin is 2.3 % wide and an estimate is within about 1.2 % of the true
sample quantile between the bin limits), interpolated inside the bin and clamped to
the exact minimum and maximum.

:func:`exact_percentile` and :func:`summarize` do the same offline on a whole array
(benchmarks), with exact order statistics.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

#: Keys of :meth:`RunningStats.as_dict` and :func:`summarize`, besides ``count``.
SUMMARY_KEYS: tuple[str, ...] = ("last", "min", "mean", "max", "p50", "p99")


class RunningStats:
    """Running summary of a stream of durations (ms).

    Parameters
    ----------
    lo_ms, hi_ms
        Range covered by the log-spaced bins (ms). Samples below ``lo_ms`` (including
        zero and negative values) fall in an underflow bin, samples at or above
        ``hi_ms`` in an overflow bin; both still count exactly in min, max and mean.
    bins_per_decade
        Histogram resolution; the relative width of a bin is ``10**(1/bins_per_decade)
        - 1``.

    Notes
    -----
    One thread writes (:meth:`add`), any thread may read. Reads never raise and never
    block the writer; a read racing with a write may see a value that is one sample
    stale or mixes two consecutive samples, which is acceptable for monitoring.
    Non-finite samples (NaN, inf) are not counted; they are tallied in ``rejected``.
    """

    def __init__(self, lo_ms: float = 1e-3, hi_ms: float = 1e4,
                 bins_per_decade: int = 100) -> None:
        if not (math.isfinite(lo_ms) and math.isfinite(hi_ms) and 0.0 < lo_ms < hi_ms):
            raise ValueError(f"expected 0 < lo_ms < hi_ms, found lo_ms={lo_ms}, hi_ms={hi_ms}")
        if bins_per_decade < 1:
            raise ValueError(f"expected bins_per_decade >= 1, found {bins_per_decade}")
        self.lo_ms = float(lo_ms)
        self.hi_ms = float(hi_ms)
        self.bins_per_decade = int(bins_per_decade)
        self._log_lo = math.log10(self.lo_ms)
        decades = math.log10(self.hi_ms) - self._log_lo
        self.n_bins = max(1, math.ceil(decades * self.bins_per_decade - 1e-9))
        # Edges are fixed at construction so that exports and estimates agree.
        self._edges_ms: list[float] = [
            min(self.hi_ms, 10.0 ** (self._log_lo + i / self.bins_per_decade))
            for i in range(self.n_bins + 1)
        ]
        self._edges_ms[0] = self.lo_ms
        self._edges_ms[-1] = self.hi_ms
        # Index 0 is the underflow bin, n_bins + 1 the overflow bin.
        self._counts: list[int] = [0] * (self.n_bins + 2)
        self.count = 0
        self.rejected = 0
        self.last_ms = 0.0
        self.min_ms = math.inf
        self.max_ms = -math.inf
        self.total_ms = 0.0

    def reset(self) -> None:
        """Forget every sample (keeps the bin layout)."""
        self.count = 0
        self.rejected = 0
        for i in range(len(self._counts)):
            self._counts[i] = 0
        self.last_ms = 0.0
        self.min_ms = math.inf
        self.max_ms = -math.inf
        self.total_ms = 0.0

    def add(self, value_ms: float) -> None:
        """Add one sample (ms). O(1), allocates no container, never raises on a number.

        Parameters
        ----------
        value_ms
            Duration (ms). Non-finite values are rejected (counted in ``rejected``).
        """
        v = float(value_ms)
        if not math.isfinite(v):
            self.rejected += 1
            return
        if v < self.lo_ms:
            idx = 0
        elif v >= self.hi_ms:
            idx = self.n_bins + 1
        else:
            idx = 1 + int((math.log10(v) - self._log_lo) * self.bins_per_decade)
            # Guard rounding of log10 at a bin edge.
            if idx > self.n_bins:
                idx = self.n_bins
            elif v < self._edges_ms[idx - 1]:
                idx -= 1
            elif v >= self._edges_ms[idx] and idx < self.n_bins:
                idx += 1
        # Written before ``count`` so that a reader seeing count > 0 sees a real min/max.
        if v < self.min_ms:
            self.min_ms = v
        if v > self.max_ms:
            self.max_ms = v
        self.last_ms = v
        self.total_ms += v
        self._counts[idx] += 1
        self.count += 1

    def extend(self, values_ms: Iterable[float]) -> None:
        """Add many samples (ms), one by one."""
        for v in values_ms:
            self.add(v)

    @property
    def mean_ms(self) -> float:
        """Mean of the samples (ms); 0.0 before the first sample."""
        n = self.count
        return self.total_ms / n if n > 0 else 0.0

    def percentile(self, p: float) -> float:
        """Estimate the p-th percentile (ms) from the histogram.

        Parameters
        ----------
        p
            Percentile in [0, 100]; values outside are clamped.

        Returns
        -------
        float
            The estimate, within the exact [min, max]; 0.0 before the first sample.
        """
        try:
            return self._percentile(p)
        except Exception:  # a torn read must never break a monitoring caller
            return 0.0

    def _percentile(self, p: float) -> float:
        counts = list(self._counts)  # one snapshot so the walk is self-consistent
        n = sum(counts)
        lo_v, hi_v = self.min_ms, self.max_ms
        if n <= 0 or not (math.isfinite(lo_v) and math.isfinite(hi_v)):
            return 0.0
        q = min(max(float(p), 0.0), 100.0) / 100.0
        if q <= 0.0:
            return lo_v
        if q >= 1.0:
            return hi_v
        # Continuous rank: the q-quantile sits at q * n samples from the bottom.
        target = q * n
        cum = 0
        for i, c in enumerate(counts):
            if c == 0:
                continue
            if cum + c >= target:
                frac = (target - cum) / c
                return min(max(self._interpolate(i, frac, lo_v, hi_v), lo_v), hi_v)
            cum += c
        return hi_v

    def _interpolate(self, idx: int, frac: float, lo_v: float, hi_v: float) -> float:
        if idx == 0:
            a, b = min(lo_v, self.lo_ms), self.lo_ms
            return a + (b - a) * frac
        if idx == self.n_bins + 1:
            a, b = self.hi_ms, max(hi_v, self.hi_ms)
            return a + (b - a) * frac
        a, b = self._edges_ms[idx - 1], self._edges_ms[idx]
        # Geometric interpolation matches the log spacing of the bins.
        return float(a * (b / a) ** frac)

    def as_dict(self) -> dict[str, float | int]:
        """Summary rounded to microseconds (3 decimals of ms).

        Returns
        -------
        dict
            ``{"count", "last", "min", "mean", "max", "p50", "p99"}``; all times are
            0.0 while ``count`` is 0. Never raises.
        """
        try:
            n = self.count
            if n <= 0:
                return {"count": 0, **{k: 0.0 for k in SUMMARY_KEYS}}
            values = {
                "last": self.last_ms,
                "min": self.min_ms,
                "mean": self.total_ms / n,
                "max": self.max_ms,
                "p50": self._percentile(50.0),
                "p99": self._percentile(99.0),
            }
            out: dict[str, float | int] = {"count": n}
            for k, v in values.items():
                out[k] = round(v, 3) if math.isfinite(v) else 0.0
            return out
        except Exception:  # a torn read must never break a monitoring caller
            return {"count": 0, **{k: 0.0 for k in SUMMARY_KEYS}}

    def histogram(self, trim: bool = False) -> dict[str, list[float] | list[int] | int]:
        """Histogram of the samples.

        Parameters
        ----------
        trim
            Drop the empty bins before the first and after the last occupied one.

        Returns
        -------
        dict
            ``{"edges_ms": [...], "counts": [...], "underflow": n, "overflow": n}``
            with ``len(edges_ms) == len(counts) + 1``; ``underflow`` counts samples
            below ``edges_ms[0]`` of the full layout (``lo_ms``) and ``overflow`` those
            at or above ``hi_ms``.
        """
        counts = list(self._counts)
        inner = counts[1:-1]
        edges = list(self._edges_ms)
        if trim:
            occupied = [i for i, c in enumerate(inner) if c]
            if occupied:
                first, last = occupied[0], occupied[-1]
                inner = inner[first : last + 1]
                edges = edges[first : last + 2]
            else:
                inner, edges = [], edges[:1]  # no samples yet: len(edges) == len(counts) + 1
        return {"edges_ms": edges, "counts": inner,
                "underflow": counts[0], "overflow": counts[-1]}


def exact_percentile(values_ms: Sequence[float] | npt.ArrayLike, p: float) -> float:
    """Exact p-th percentile of an array, interpolated linearly between order statistics.

    Uses the common definition (rank ``p / 100 * (n - 1)`` in the sorted data, as numpy's
    default ``"linear"`` method).

    Parameters
    ----------
    values_ms
        Samples, any shape (flattened); non-finite values are ignored.
    p
        Percentile in [0, 100].

    Raises
    ------
    ValueError
        When ``p`` is outside [0, 100] or no finite sample is given.
    """
    return exact_percentiles(values_ms, (p,))[0]


def exact_percentiles(values_ms: Sequence[float] | npt.ArrayLike,
                      ps: Sequence[float]) -> list[float]:
    """Exact percentiles of an array (one sort for all of ``ps``); see :func:`exact_percentile`.

    Raises
    ------
    ValueError
        When a percentile is outside [0, 100] or no finite sample is given.
    """
    arr = _finite_sorted(values_ms)
    n = arr.shape[0]
    out: list[float] = []
    for p in ps:
        pf = float(p)
        if not 0.0 <= pf <= 100.0:
            raise ValueError(f"expected a percentile in [0, 100], found {p!r}")
        rank = pf / 100.0 * (n - 1)
        i = math.floor(rank)
        j = min(i + 1, n - 1)
        frac = rank - i
        out.append(float(arr[i] + (arr[j] - arr[i]) * frac))
    return out


def summarize(values_ms: Sequence[float] | npt.ArrayLike) -> dict[str, float | int]:
    """Exact offline summary of durations, with the keys of :meth:`RunningStats.as_dict`.

    Parameters
    ----------
    values_ms
        Samples (ms) in time order (``last`` is the final one); non-finite values are
        ignored.

    Returns
    -------
    dict
        ``{"count", "last", "min", "mean", "max", "p50", "p99"}`` rounded to
        microseconds.

    Raises
    ------
    ValueError
        When no finite sample is given.
    """
    flat = np.asarray(values_ms, dtype=float).ravel()
    finite = flat[np.isfinite(flat)]
    if finite.size == 0:
        raise ValueError(f"expected at least one finite sample, found {flat.size} values "
                         "and none finite")
    p50, p99 = exact_percentiles(finite, (50.0, 99.0))
    values = {
        "last": float(finite[-1]),
        "min": float(finite.min()),
        "mean": float(finite.mean()),
        "max": float(finite.max()),
        "p50": p50,
        "p99": p99,
    }
    out: dict[str, float | int] = {"count": int(finite.size)}
    for k, v in values.items():
        out[k] = round(v, 3)
    return out


def _finite_sorted(values_ms: Sequence[float] | npt.ArrayLike) -> npt.NDArray[np.float64]:
    try:
        flat = np.asarray(values_ms, dtype=float).ravel()
    except (TypeError, ValueError) as err:
        raise ValueError(f"expected an array of numbers, found {type(values_ms).__name__}"
                         ) from err
    finite = np.sort(flat[np.isfinite(flat)])
    if finite.size == 0:
        raise ValueError(f"expected at least one finite sample, found {flat.size} values "
                         "and none finite")
    return finite
