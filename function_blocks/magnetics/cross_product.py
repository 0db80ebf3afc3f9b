"""Row-wise cross product of (M, 3) arrays without np.cross's per-call overhead."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def cross_rows(a: FloatArray, b: FloatArray, out: FloatArray) -> FloatArray:
    """``out[m] = a[m] x b[m]`` for shapes (M, 3) (``a`` may also be (3,)).

    ``np.cross`` costs about 40 us per call on 25 rows here, mostly axis handling;
    the solver needs several per iteration.

    Returns
    -------
    numpy.ndarray
        ``out``, shape (M, 3); must not alias ``a`` or ``b``.
    """
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    np.multiply(ay, bz, out=out[:, 0])
    out[:, 0] -= az * by
    np.multiply(az, bx, out=out[:, 1])
    out[:, 1] -= ax * bz
    np.multiply(ax, by, out=out[:, 2])
    out[:, 2] -= ay * bx
    return out
