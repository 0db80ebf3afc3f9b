"""The LmPoseEstimator function block in cycles, with faults and parameters."""

from __future__ import annotations

import numpy as np
import pytest

from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.estimate_result import EstimateStatus
from function_blocks.magnetics.lm_block import LmPoseEstimator
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from runtime.faults import Fault, Severity
from runtime.function_block import CycleContext
from runtime.process_image import Quality


def readings(pose: Pose) -> np.ndarray:
    return MeasurementModel(CylinderModel(), SensorArray.grid()).predict(pose)


def make_ctx(faults: list[Fault], cycle: int) -> CycleContext:
    return CycleContext(now_s=cycle * 0.01, dt_s=0.01, cycle=cycle, report=faults.append)


ONE_CYCLE = {"cold_start_evaluations_per_cycle": 32767}
"""Parameters that run a cold start within one cycle (for tests about other things)."""


def test_block_tracks_and_reports() -> None:
    block = LmPoseEstimator("lm", ONE_CYCLE, {"field_mT": (25,), "valid": (25,)})
    faults: list[Fault] = []
    true = Pose.from_angles([3.0, -4.0, 45.0], 20.0, 30.0)
    for cycle in range(3):
        block.field_mT[:] = readings(true)
        block.call(make_ctx(faults, cycle))
    assert block.ok and block.status == int(EstimateStatus.OK)
    assert block.x_mm == pytest.approx(3.0, abs=1e-3)
    assert block.y_mm == pytest.approx(-4.0, abs=1e-3)
    assert block.z_mm == pytest.approx(45.0, abs=1e-3)
    assert block.theta_deg == pytest.approx(20.0, abs=1e-3)
    assert block.phi_deg == pytest.approx(30.0, abs=1e-3)
    assert 0.0 < block.sigma_x_mm < 1.0 and 0.0 < block.sigma_z_mm < 1.0
    assert isinstance(block.iterations, int) and block.iterations >= 1
    assert faults == []


def test_lost_track_raises_one_warning_and_holds_the_pose() -> None:
    block = LmPoseEstimator("lm", {"model": "dipole", **ONE_CYCLE}, {"field_mT": (25,)})
    faults: list[Fault] = []
    true = Pose.from_angles([0.0, 0.0, 40.0], 0.0, 0.0)
    field = MeasurementModel(block.estimator().model, SensorArray.grid()).predict(true)
    block.field_mT[:] = field
    block.call(make_ctx(faults, 0))
    assert block.ok
    block.field_mT[:] = 0.0  # magnet gone
    for cycle in (1, 2, 3):
        block.call(make_ctx(faults, cycle))
    assert not block.ok and block.status == int(EstimateStatus.LOST)
    assert block.z_mm == pytest.approx(40.0, abs=1e-3)
    assert len(faults) == 1
    assert faults[0].severity is Severity.WARNING and faults[0].code == "track_lost"
    block.field_mT[:] = field
    block.call(make_ctx(faults, 4))
    assert block.ok


def test_bad_input_quality_and_invalid_channels() -> None:
    block = LmPoseEstimator("lm", ONE_CYCLE, {"field_mT": (25,), "valid": (25,)})
    true = Pose.from_angles([-5.0, 5.0, 50.0], 10.0, 0.0)
    block.field_mT[:] = readings(true)
    block.field_mT[3] = 99.0
    block.valid[3] = False
    faults: list[Fault] = []
    block.call(make_ctx(faults, 0))
    assert block.ok and block.x_mm == pytest.approx(-5.0, abs=1e-3)
    block.input_qualities["field_mT"] = Quality.BAD
    block.call(make_ctx(faults, 1))
    assert not block.ok


def test_reset_track_forces_a_cold_start() -> None:
    block = LmPoseEstimator("lm", ONE_CYCLE, {"field_mT": (25,)})
    faults: list[Fault] = []
    block.field_mT[:] = readings(Pose.from_angles([0.0, 0.0, 45.0], 0.0, 0.0))
    block.call(make_ctx(faults, 0))
    tracker = block._tracker
    assert tracker.last_pose is not None
    block.reset_track = True
    block.call(make_ctx(faults, 1))
    assert block.ok
    block.call(make_ctx(faults, 2))  # still held True: no new edge
    assert block.ok


def test_parameters_and_shapes_are_checked() -> None:
    with pytest.raises(ValueError, match="model: expected one of"):
        LmPoseEstimator("lm", {"model": "sphere"})
    with pytest.raises(ValueError, match="sensor_mode"):
        LmPoseEstimator("lm", {"sensor_mode": "xy"})
    with pytest.raises(ValueError, match=r"expected 25 readings .* found shape \(24,\)"):
        LmPoseEstimator("lm", {}, {"field_mT": (24,)})
    with pytest.raises(ValueError, match="z_min_mm < z_max_mm"):
        LmPoseEstimator("lm", {"z_min_mm": 90.0, "z_max_mm": 80.0})
    block = LmPoseEstimator("lm", {"sensor_mode": "xyz", "rows": 3, "cols": 3},
                            {"field_mT": (27,)})
    assert block.estimator().array.three_axis
    block.set_param("model", "dipole")
    assert block.estimator().model.name == "dipole"


def test_failed_cold_starts_back_off() -> None:
    block = LmPoseEstimator("lm", {"cold_start_interval_cycles": 4, **ONE_CYCLE},
                            {"field_mT": (25,)})
    faults: list[Fault] = []
    rng = np.random.default_rng(3)
    block.field_mT[:] = rng.normal(0.0, 2.0, 25)  # strong, but no magnet's pattern
    searched = []
    for cycle in range(9):
        block.call(make_ctx(faults, cycle))
        searched.append(block.iterations > 0)  # 0 when the cycle skipped the search
    assert not block.ok
    # A search at cycle 0, then none until cycle 4, then again at 4 and 8.
    assert [c for c, s in enumerate(searched) if s] == [0, 4, 8]


def _counting_model_calls(block: LmPoseEstimator) -> list[int]:
    """Wrap the block's field-model calls; the list holds the count of each cycle."""
    measurement = block.estimator().measurement
    evaluate = measurement.evaluate
    counts = [0]

    def counted(*args: object) -> object:
        counts[-1] += 1
        return evaluate(*args)  # type: ignore[arg-type]

    measurement.evaluate = counted  # type: ignore[method-assign]
    return counts


def test_cold_start_is_spread_over_cycles_within_the_budget() -> None:
    true = Pose.from_angles([12.0, -7.0, 55.0], 35.0, 120.0)
    field = readings(true)
    one = LmPoseEstimator("lm", ONE_CYCLE, {"field_mT": (25,)})
    one.field_mT[:] = field
    one.call(make_ctx([], 0))
    assert one.ok and not one.searching
    budget = 4
    block = LmPoseEstimator("lm", {"cold_start_evaluations_per_cycle": budget},
                            {"field_mT": (25,)})
    counts = _counting_model_calls(block)
    faults: list[Fault] = []
    block.field_mT[:] = field
    cycle = 0
    block.call(make_ctx(faults, cycle))
    # The grid search fills the first cycle's budget; the LM refinement follows.
    assert block.searching and not block.ok and counts == [0]
    while block.searching:
        cycle += 1
        counts.append(0)
        block.call(make_ctx(faults, cycle))
        assert cycle < 200
    assert cycle >= 3 and block.ok and faults == []
    # Each cycle stays within its budget, plus the warm solve of the cycle it ends in.
    assert max(counts[:-1]) <= budget
    assert counts[-1] <= budget + block.max_iterations + 1
    # The same pose as the search run in one cycle.
    for name in ("x_mm", "y_mm", "z_mm", "theta_deg", "phi_deg"):
        assert getattr(block, name) == pytest.approx(getattr(one, name), abs=1e-6)
    assert block.x_mm == pytest.approx(12.0, abs=1e-3)


def test_reset_track_during_a_search_starts_it_again() -> None:
    block = LmPoseEstimator("lm", {"cold_start_evaluations_per_cycle": 2},
                            {"field_mT": (25,)})
    block.field_mT[:] = readings(Pose.from_angles([0.0, 5.0, 45.0], 10.0, 0.0))
    block.call(make_ctx([], 0))
    block.call(make_ctx([], 1))
    assert block.searching
    block.field_mT[:] = readings(Pose.from_angles([-20.0, 5.0, 50.0], 10.0, 0.0))
    block.reset_track = True
    cycle = 2
    block.call(make_ctx([], cycle))
    while block.searching:
        cycle += 1
        block.call(make_ctx([], cycle))
    assert block.ok and block.x_mm == pytest.approx(-20.0, abs=1e-3)
