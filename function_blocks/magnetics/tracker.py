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
    predict
        Warm-start from the last position moved by the last sample-to-sample change
        (constant velocity) instead of the last position itself: a moving magnet
        then converges in one LM step instead of two or three.
    """

    def __init__(self, estimator: LmEstimator, recover_in_same_sample: bool = False,
                 predict: bool = True) -> None:
        self.estimator = estimator
        self.recover_in_same_sample = recover_in_same_sample
        self.predict = predict
        self._last: Pose | None = None
        self._velocity_mm = np.zeros(3)
        self._scale = 1.0

    @property
    def last_pose(self) -> Pose | None:
        """Warm start of the next sample, None when the next sample cold-starts."""
        return self._last

    def reset(self) -> None:
        """Forget the track: the next sample cold-starts."""
        self._last = None
        self._velocity_mm = np.zeros(3)
        self._scale = 1.0

    def adopt(self, result: EstimateResult) -> None:
        """Take a cold start's result (run apart, on an earlier sample) as the warm
        start of the next sample; a LOST result forgets the track."""
        if result.status is EstimateStatus.LOST:
            self.reset()
            return
        self._last = result.pose
        self._velocity_mm = np.zeros(3)
        self._scale = result.scale

    def step(self, measured: FloatArray,
             valid: NDArray[np.bool_] | None = None) -> EstimateResult:
        """Estimate one sample (shapes as :meth:`LmEstimator.solve`)."""
        start = self._last
        if start is not None and self.predict:
            start = Pose.from_checked(start.position_mm + self._velocity_mm, start.axis)
        result = self.estimator.solve(measured, valid, start, self._scale)
        if (result.status is EstimateStatus.LOST and self._last is not None
                and self.recover_in_same_sample):
            result = self.estimator.solve(measured, valid, None, 1.0)
        if result.status is EstimateStatus.LOST:
            self.reset()
        else:
            if self._last is not None and not result.cold_started:
                self._velocity_mm = result.pose.position_mm - self._last.position_mm
            else:
                self._velocity_mm = np.zeros(3)
            self._last = result.pose
            self._scale = result.scale
        return result
