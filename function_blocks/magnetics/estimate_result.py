"""What one pose estimate returns: pose, quality figures and a status."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from function_blocks.magnetics.field_model import FloatArray
from function_blocks.magnetics.pose import Pose


class EstimateStatus(IntEnum):
    """Outcome of a solve; the value is what the block publishes as ``status``."""

    OK = 0
    """Converged, residual near the noise level, pose inside the sensing volume."""
    NOT_CONVERGED = 1
    """Iteration cap reached; the pose is the best found and may still be usable."""
    LOST = 2
    """Residual far above the noise, too little signal, too few valid channels or a
    pose outside the sensing volume: the track is lost and needs a cold start."""


@dataclass(frozen=True)
class EstimateResult:
    """Result of :meth:`LmEstimator.solve`.

    Attributes
    ----------
    pose
        Estimated pose (array frame).
    scale
        Moment scale (1 unless fitted).
    residual_rms_mT
        RMS of measured minus modelled readings over the valid channels (mT).
    iterations
        LM iterations (steps tried) of the winning solve.
    status
        Outcome.
    covariance
        Covariance of (x_mm, y_mm, z_mm, theta_deg, phi_deg), shape (5, 5), in mm^2,
        mm deg, deg^2; ``sigma^2 (J^T J)^-1`` with sigma the configured noise or the
        residual.
    cost
        Sum of squared residuals (mT^2).
    evaluations
        Field-model calls used (all candidates of a cold start included).
    cold_started
        True when the result comes from a cold start.
    message
        Why the status is not OK, else empty.
    """

    pose: Pose
    scale: float
    residual_rms_mT: float
    iterations: int
    status: EstimateStatus
    covariance: FloatArray
    cost: float
    evaluations: int = 0
    cold_started: bool = False
    message: str = ""

    @property
    def sigma_mm(self) -> FloatArray:
        """Standard deviations of x, y, z (mm), shape (3,)."""
        out: FloatArray = np.sqrt(np.clip(np.diag(self.covariance)[:3], 0.0, None))
        return out

    @property
    def ok(self) -> bool:
        """True for status OK."""
        return self.status is EstimateStatus.OK
