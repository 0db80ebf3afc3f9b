"""Cramer-Rao lower bound of the pose for white reading noise."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.estimator import pose_covariance
from function_blocks.magnetics.field_model import FieldModel, FloatArray
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray


def cramer_rao_covariance(model: FieldModel, array: SensorArray, pose: Pose, noise_mT: float,
                          scale: float = 1.0, fit_scale: bool = False,
                          valid: NDArray[np.bool_] | None = None) -> FloatArray:
    """Lowest covariance any unbiased estimator reaches at a true pose.

    Parameters
    ----------
    model, array
        Field model and sensor geometry.
    pose
        True pose.
    noise_mT
        White noise per reading (mT rms).
    scale
        True moment scale.
    fit_scale
        Whether the scale is unknown too (it then widens the bound).
    valid
        Per-sensor mask, shape (N,); None for all.

    Returns
    -------
    numpy.ndarray
        Covariance of (x_mm, y_mm, z_mm, theta_deg, phi_deg), shape (5, 5).
    """
    if not noise_mT > 0.0:
        raise ValueError(f"expected noise_mT > 0, found {noise_mT}")
    _, jac = MeasurementModel(model, array).evaluate(pose, scale)
    n_par = 6 if fit_scale else 5
    j = jac[:, :n_par]
    if valid is not None:
        j = j[np.asarray(valid, dtype=bool)[array.reading_sensor]]
    return pose_covariance(pose, j.T @ j, noise_mT**2)


def cramer_rao_bound(model: FieldModel, array: SensorArray, pose: Pose, noise_mT: float,
                     scale: float = 1.0, fit_scale: bool = False,
                     valid: NDArray[np.bool_] | None = None) -> FloatArray:
    """Per-axis standard-deviation bound of (x, y, z) in mm and (theta, phi) in deg.

    Same parameters as :func:`cramer_rao_covariance`; returns shape (5,).
    """
    cov = cramer_rao_covariance(model, array, pose, noise_mT, scale, fit_scale, valid)
    out: FloatArray = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return out
