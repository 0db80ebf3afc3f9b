"""Checks of numbers given in a project that the runtime would trip over later.

YAML reads ``.nan`` and ``.inf`` as floats, and a NaN passes every ``<`` and ``>``
comparison, so a ``cutoff_hz: .nan`` passes a port's ``minimum`` and an
``initial: .nan`` passes ``min: 0, max: 1``; the run then faults at t = 0 or starts
outside its limits. These checks make ``plc validate`` refuse them instead.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from runtime.iec_types import IecType


def non_finite_issue(iec_type: IecType, value: Any) -> str | None:
    """The problem of a non-finite number in a REAL/LREAL/TIME value, or None.

    Parameters
    ----------
    iec_type
        Element type of the port or variable; only real types are checked.
    value
        A scalar, a list or a numpy array (any shape).
    """
    if not iec_type.is_real or isinstance(value, str):
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None  # not numeric: the type check reports it
    if arr.ndim == 0:
        x = float(arr)
        return None if math.isfinite(x) else f"expected a finite number, found {x}"
    bad = np.flatnonzero(~np.isfinite(arr.ravel()))
    if bad.size:
        i = int(bad[0])
        return f"expected finite numbers, found {arr.ravel()[i]} at index {i}"
    return None


def range_issue(value: Any, minimum: float | None, maximum: float | None) -> str | None:
    """The problem of a value (scalar or array) outside ``[minimum, maximum]``, or None."""
    if isinstance(value, (str, bool)) or (minimum is None and maximum is None):
        return None
    try:
        arr = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        return None
    if arr.size == 0:
        return None
    lo, hi = float(arr.min()), float(arr.max())
    if minimum is not None and lo < minimum:
        return f"expected a value >= min {minimum:g}, found {lo:g}"
    if maximum is not None and hi > maximum:
        return f"expected a value <= max {maximum:g}, found {hi:g}"
    return None
