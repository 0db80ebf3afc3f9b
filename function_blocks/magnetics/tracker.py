"""Sample-to-sample tracking: warm start from the last pose, cold start when lost."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.estimate_result import EstimateResult, EstimateStatus
from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.field_model import FloatArray
from function_blocks.magnetics.pose import Pose


class PoseTracker:
    """Keeps the last good pose and decides between warm and cold starts.

    Parameters
    ----------
    estimator
        The solver.
    recover_in_same_sample
        When a warm-started solve comes out LOST, run the cold start on the same
        sample at once (offline use). When False (the 10 ms cycle), the cold start
        runs at the next sample so that no cycle pays for both.
    """

    def __init__(self, estimator: LmEstimator, recover_in_same_sample: bool = False) -> None:
        self.estimator = estimator
        self.recover_in_same_sample = recover_in_same_sample
        self._last: Pose | None = None
        self._scale = 1.0

    @property
    def last_pose(self) -> Pose | None:
        """Warm start of the next sample, None when the next sample cold-starts."""
        return self._last

    def reset(self) -> None:
        """Forget the track: the next sample cold-starts."""
        self._last = None
        self._scale = 1.0

    def step(self, measured: FloatArray,
             valid: NDArray[np.bool_] | None = None) -> EstimateResult:
        """Estimate one sample (shapes as :meth:`LmEstimator.solve`)."""
        result = self.estimator.solve(measured, valid, self._last, self._scale)
        if (result.status is EstimateStatus.LOST and self._last is not None
                and self.recover_in_same_sample):
            result = self.estimator.solve(measured, valid, None, 1.0)
        if result.status is EstimateStatus.LOST:
            self._last = None
            self._scale = 1.0
        else:
            self._last = result.pose
            self._scale = result.scale
        return result
