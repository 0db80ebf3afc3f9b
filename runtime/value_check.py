"""The one check of a number against finiteness and ``[minimum, maximum]``, and its words.

Every place a value from outside is checked uses it: the settings schema walk
(:mod:`runtime.schema_walk`), a block's ports (:meth:`runtime.function_block.Port.check`),
a variable's writes and forces (:meth:`runtime.process_image.Variable.checked_value`)
and a project's initial and safe values (:mod:`io_config.checks.variables`), so that a
value refused in one is refused, in the same words, in all.

A NaN passes every ``<`` and ``>`` comparison, so finiteness is checked first wherever
a real number may arrive.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from runtime.iec_types import IecType


def shown(x: float) -> str:
    """A number as the messages write it: integral values without a fraction, every
    other one to 15 significant digits (nothing rounded away from what was given)."""
    return f"{x:.15g}"


def finite_problem(value: Any, iec_type: IecType | None = None) -> str | None:
    """The problem of a non-finite number in ``value`` (a scalar, a list or an array of
    any shape), or None; values that are not numbers are left to the type check.

    Parameters
    ----------
    value
        What arrived.
    iec_type
        The element type it is for: only a real type (REAL, LREAL, TIME) is checked.
    """
    if isinstance(value, (str, bool)) or (iec_type is not None and not iec_type.is_real):
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return None
    if arr.ndim == 0:
        x = float(arr)
        return None if math.isfinite(x) else f"expected a finite number, found {x}"
    bad = np.flatnonzero(~np.isfinite(arr.ravel()))
    if bad.size:
        i = int(bad[0])
        return f"expected finite numbers, found {arr.ravel()[i]} at index {i}"
    return None


def range_problem(value: Any, minimum: float | None, maximum: float | None) -> str | None:
    """The problem of ``value`` (a finite scalar, list or array) outside
    ``[minimum, maximum]`` (None: unbounded on that side), or None; the smallest (or
    largest) element is the one named."""
    if (minimum is None and maximum is None) or isinstance(value, (str, bool)):
        return None
    if isinstance(value, int):  # exact: a LINT beyond 2**53 is not rounded to a float
        if minimum is not None and value < minimum:
            return f"expected a value >= {shown(minimum)}, found {value}"
        if maximum is not None and value > maximum:
            return f"expected a value <= {shown(maximum)}, found {value}"
        return None
    try:
        arr = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError, OverflowError):
        return None
    if arr.size == 0:
        return None
    lo, hi = float(arr.min()), float(arr.max())
    if minimum is not None and lo < minimum:
        return f"expected a value >= {shown(minimum)}, found {shown(lo)}"
    if maximum is not None and hi > maximum:
        return f"expected a value <= {shown(maximum)}, found {shown(hi)}"
    return None
