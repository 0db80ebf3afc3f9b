"""Orthonormal frames around a unit axis, defined without a singular direction."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def axis_frame(axis: FloatArray) -> FloatArray:
    """Rotation matrix whose third column is ``axis``.

    Uses the branchless construction of Duff et al. (2017, "Building an orthonormal
    basis, revisited"), continuous everywhere except across the plane ``z = 0`` where
    the sign switches; it never divides by a vanishing number, so the frame is
    well defined at ``theta = 0`` (where a spherical-angle frame is not).

    Parameters
    ----------
    axis
        Unit vector, shape (3,).

    Returns
    -------
    numpy.ndarray
        Shape (3, 3); columns ``t1, t2, axis`` form a right-handed orthonormal basis.
    """
    x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
    sign = math.copysign(1.0, z)
    a = -1.0 / (sign + z)
    b = x * y * a
    frame = np.empty((3, 3))
    frame[:, 0] = (1.0 + sign * x * x * a, sign * b, -sign * x)
    frame[:, 1] = (b, sign + y * y * a, -y)
    frame[:, 2] = (x, y, z)
    return frame
