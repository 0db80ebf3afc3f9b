"""The fitted field block reproduces the estimator's own model readings."""

from __future__ import annotations

import numpy as np

from function_blocks.magnetics.fitted_field import FittedField
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.model_factory import make_field_model
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from runtime.function_block import CycleContext


def test_matches_the_measurement_model() -> None:
    block = FittedField("fit", {})
    pose = Pose.from_angles([3.0, -4.0, 42.0], 20.0, 60.0)
    block.x_mm, block.y_mm, block.z_mm = 3.0, -4.0, 42.0
    block.theta_deg, block.phi_deg, block.ok = 20.0, 60.0, True
    block.call(CycleContext())
    expected = MeasurementModel(make_field_model("cylinder"), SensorArray.grid()).predict(pose)
    np.testing.assert_allclose(block.fitted_mT, expected, rtol=1e-12, atol=1e-12)


def test_invalid_pose_gives_nan() -> None:
    block = FittedField("fit", {})
    block.ok = False
    block.call(CycleContext())
    assert np.isnan(block.fitted_mT).all()
