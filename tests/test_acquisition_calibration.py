"""Calibration and baseline dicts: round trip and errors that name the key."""

from __future__ import annotations

import numpy as np
import pytest

from function_blocks.acquisition.calibration import (
    CalibrationFileError,
    HallBaseline,
    HallCalibration,
    parse_baseline,
    parse_calibration,
    serialize_baseline,
    serialize_calibration,
)
from runtime.errors import ConfigError


def test_calibration_round_trip() -> None:
    cal = HallCalibration(gain=np.linspace(0.99, 1.01, 25), offset_mT=np.linspace(-1, 1, 25))
    back = parse_calibration(serialize_calibration(cal), channels=25)
    np.testing.assert_array_equal(back.gain, cal.gain)
    np.testing.assert_array_equal(back.offset_mT, cal.offset_mT)


def test_calibration_scalar_and_mapping_forms() -> None:
    data = {"channels": 3, "gain": 1.01, "offset_mT": {"hes00": 0.1, "hes01": 0.2, "hes02": 0.3}}
    cal = parse_calibration(data)
    np.testing.assert_allclose(cal.gain, [1.01] * 3)
    np.testing.assert_allclose(cal.offset_mT, [0.1, 0.2, 0.3])


def test_baseline_round_trip() -> None:
    b = HallBaseline(baseline_mT=np.arange(25) * 0.001, samples=100, captured_at_s=3.5)
    back = parse_baseline(serialize_baseline(b), channels=25)
    np.testing.assert_array_equal(back.baseline_mT, b.baseline_mT)
    assert back.samples == 100 and back.captured_at_s == 3.5


def test_errors_name_key_and_what_was_found() -> None:
    data = {"kind": "hall_calibration", "gain": [1.0, "x", 1.0], "offset_mT": [0.0] * 4,
            "colour": "red"}
    with pytest.raises(CalibrationFileError) as info:
        parse_calibration(data, channels=3)
    problems = dict(info.value.problems)
    assert "found 'x'" in problems["gain[1]"]
    assert "expected 3 values, found 4" in problems["offset_mT"]
    assert "unknown key" in problems["colour"]
    assert isinstance(info.value, ConfigError)


def test_baseline_errors() -> None:
    with pytest.raises(CalibrationFileError, match="baseline_mT: missing required key"):
        parse_baseline({"kind": "hall_baseline"})
    with pytest.raises(CalibrationFileError, match=r"kind: expected 'hall_baseline'"):
        parse_baseline({"kind": "hall_calibration", "baseline_mT": [0.0]})
    with pytest.raises(CalibrationFileError, match="channels: expected 25"):
        parse_baseline({"channels": 24, "baseline_mT": 0.0}, channels=25)
    with pytest.raises(CalibrationFileError, match="missing channels hes02"):
        parse_baseline({"channels": 3, "baseline_mT": {"hes00": 0.0, "hes01": 0.0}})
    with pytest.raises(CalibrationFileError, match="expected a mapping, found list"):
        parse_baseline([1, 2])


def test_negative_gain_refused() -> None:
    with pytest.raises(CalibrationFileError, match=r"gain\[1\]: expected a positive gain"):
        parse_calibration({"gain": [1.0, -1.0]})
