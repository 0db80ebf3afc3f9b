"""Interface of a magnet field model: field and its spatial gradient, batched."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class FieldModel(ABC):
    """Flux density of one axisymmetric magnet, in the array frame.

    All methods take points relative to the magnet centre, so the same model serves
    any pose; the field is linear in the remanence, so a moment scale multiplies it.

    Attributes
    ----------
    name
        Short model name (``"dipole"``, ``"cylinder"``).
    dipole_moment_mT_mm3
        ``mu0 * m / (4 pi)`` of the magnet (mT mm^3): ``Br * V / (4 pi)`` with Br in mT
        and V in mm^3; the far-field strength, used by the cold start.
    """

    name: str = ""
    dipole_moment_mT_mm3: float = 0.0

    @abstractmethod
    def field(self, r_mm: FloatArray, axis: FloatArray) -> FloatArray:
        """Flux density at points.

        Parameters
        ----------
        r_mm
            Points minus magnet centre (mm), shape (N, 3).
        axis
            Unit magnetization axis, shape (3,).

        Returns
        -------
        numpy.ndarray
            B (mT), shape (N, 3).
        """

    @abstractmethod
    def field_and_gradient(self, r_mm: FloatArray,
                           axis: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Flux density and its spatial gradient at points, in one vectorized pass.

        Parameters
        ----------
        r_mm
            Points minus magnet centre (mm), shape (N, 3).
        axis
            Unit magnetization axis, shape (3,).

        Returns
        -------
        (field_mT, gradient_mT_per_mm)
            B (mT), shape (N, 3), and ``G[n, i, j] = dB_i / dr_j`` (mT/mm), shape
            (N, 3, 3), symmetric and traceless outside the magnet.
        """

    def field_and_projected_gradient(
            self, r_mm: FloatArray, axis: FloatArray,
            sensor_axes: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Flux density and the gradient contracted with sensor axes.

        What a single-axis sensor array needs: the reading ``s . B`` has the spatial
        gradient ``s^T G``, so a model can skip the full (N, 3, 3) gradient. This
        default derives it from :meth:`field_and_gradient`; models override it with a
        cheaper closed form.

        Parameters
        ----------
        r_mm
            Points minus magnet centre (mm), shape (N, 3).
        axis
            Unit magnetization axis, shape (3,).
        sensor_axes
            Unit sensing axes, shape (3,) (one axis for all points) or (N, 3).

        Returns
        -------
        (field_mT, projected_mT_per_mm)
            B (mT), shape (N, 3), and ``P[n, j] = sum_i s[n, i] dB_i / dr_j``
            (mT/mm), shape (N, 3).
        """
        field, grad = self.field_and_gradient(r_mm, axis)
        s = np.broadcast_to(sensor_axes, field.shape)
        projected: FloatArray = np.einsum("ni,nij->nj", s, grad)
        return field, projected
