"""CalibrationSequence: targets through the pattern, settle and dwell, recording, timeout."""

from __future__ import annotations

import numpy as np

from function_blocks.acquisition.calibration_sequence import CalibrationSequence, SequenceState
from runtime.faults import Fault
from runtime.function_block import CycleContext

N = 4


class Rig:
    """The sequence against an ideal axis that reaches any target after ``travel`` cycles."""

    def __init__(self, travel: int = 5, stuck: bool = False, **params: object) -> None:
        shapes: dict[str, tuple[int, ...]] = {"field_mT": (N,), "valid": (N,)}
        self.block = CalibrationSequence("seq", params=dict(params), shapes=shapes)
        self.block.field_mT = np.zeros(N)
        self.block.valid = np.ones(N, dtype=bool)
        self.ee = np.array([10.0, -5.0])
        self.target = self.ee.copy()
        self.left = 0
        self.travel = travel
        self.stuck = stuck
        self.faults: list[Fault] = []
        self.cycle = 0

    def step(self, start: bool = False) -> None:
        b = self.block
        b.start = start
        b.ee_x_mm, b.ee_y_mm = float(self.ee[0]), float(self.ee[1])
        b.in_position = self.left == 0 and not self.stuck
        # The field tells where the array is: the recording must pair them.
        b.field_mT = np.array([self.ee[0], self.ee[1], 1.0, 2.0])
        b.call(CycleContext(now_s=self.cycle * 0.01, dt_s=0.01, cycle=self.cycle,
                            report=self.faults.append))
        new = np.array([b.target_x_mm, b.target_y_mm])
        if not np.allclose(new, self.target):
            self.target = new
            self.left = self.travel
        if self.left > 0:
            self.left -= 1
            if self.left == 0:
                self.ee = self.target.copy()
        self.cycle += 1


def test_walks_the_pattern_and_records_each_dwell() -> None:
    rig = Rig(points_per_side=3, half_width_mm=8.0, settle_s=0.05, dwell_s=0.1)
    for _ in range(3):
        rig.step()
    assert rig.block.state == int(SequenceState.IDLE)
    assert (rig.block.target_x_mm, rig.block.target_y_mm) == (10.0, -5.0)  # holds still
    rig.step(start=True)
    assert rig.block.busy and rig.block.positions == 9
    for _ in range(400):
        rig.step(start=True)
        if rig.block.done:
            break
    assert rig.block.done and not rig.block.busy and rig.block.progress_pct == 100.0
    t, ee, field = rig.block.recording()
    assert ee.shape == (90, 2) and field.shape == (90, N)
    # Only samples at rest on a pattern position, each with its own field.
    assert np.allclose(field[:, 0:2], ee)
    positions = np.unique(np.round(ee, 6), axis=0)
    assert positions.shape == (9, 2)
    assert np.allclose(np.sort(np.unique(positions[:, 0])), [2.0, 10.0, 18.0])
    assert np.all(np.diff(t) > 0)
    assert rig.faults == []


def test_invalid_channels_are_recorded_as_nan() -> None:
    rig = Rig(points_per_side=2, settle_s=0.0, dwell_s=0.02)
    rig.block.valid = np.array([True, False, True, True])
    rig.step(start=True)
    for _ in range(200):
        rig.step(start=True)
        rig.block.valid = np.array([True, False, True, True])
    _, _, field = rig.block.recording()
    assert field.shape[0] == 8 and np.all(np.isnan(field[:, 1]))
    assert np.all(np.isfinite(field[:, [0, 2, 3]]))


def test_axis_that_never_arrives_stops_the_sequence_with_a_fault() -> None:
    rig = Rig(stuck=True, move_timeout_s=0.5)
    rig.step(start=True)
    for _ in range(100):
        rig.step(start=True)
    assert rig.block.error and rig.block.state == int(SequenceState.ERROR)
    assert [f.code for f in rig.faults] == ["calibration_move_timeout"]
    assert "did not reach position 1" in rig.faults[0].message
