"""``MC_ReadParameter`` / ``MC_WriteParameter``: PLCopen parameter numbers on an axis."""

from __future__ import annotations

import pytest
from motion_rig import AxisRig, powered_rig

from function_blocks.motion import MC_ReadParameter, MC_WriteParameter
from runtime.motion.axis_parameters import AxisParameter, read_parameter, write_parameter
from runtime.motion.command import CommandStatus
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState

P = AxisParameter


def test_the_numbers_are_plcopens() -> None:
    assert [int(p) for p in (P.COMMANDED_POSITION, P.SW_LIMIT_POS, P.MAX_POSITION_LAG,
                             P.MAX_VELOCITY_APPL, P.MAX_DECELERATION_APPL,
                             P.MAX_JERK_APPL)] == [1, 2, 7, 9, 15, 17]


def test_read_gives_the_yaml_settings() -> None:
    axis = powered_rig().axis
    expected = {P.SW_LIMIT_POS: 500.0, P.SW_LIMIT_NEG: -500.0, P.ENABLE_LIMIT_POS: 1.0,
                P.ENABLE_POS_LAG_MONITORING: 1.0, P.MAX_POSITION_LAG: 2.0,
                P.MAX_VELOCITY_SYSTEM: 100.0, P.MAX_VELOCITY_APPL: 100.0,
                P.MAX_ACCELERATION_SYSTEM: 1000.0, P.MAX_JERK_SYSTEM: 20000.0,
                P.COMMANDED_POSITION: 0.0, P.COMMANDED_VELOCITY: 0.0}
    for number, value in expected.items():
        assert read_parameter(axis, number) == value, number
    assert read_parameter(axis, 0) is None and read_parameter(axis, 18) is None


def test_a_lower_application_velocity_limits_the_next_move() -> None:
    rig = powered_rig()
    assert write_parameter(rig.axis, P.MAX_VELOCITY_APPL, 25.0) is McErrorId.NONE
    move = rig.axis.move_absolute(50.0, 100.0)
    peak = 0.0
    while move.busy:
        rig.cycle()
        peak = max(peak, abs(rig.axis.setpoint.velocity))
    assert peak == pytest.approx(25.0)
    assert write_parameter(rig.axis, P.MAX_VELOCITY_APPL, 100.5) is McErrorId.INVALID_PARAMETER
    assert write_parameter(rig.axis, P.MAX_JERK_APPL, 0.0) is McErrorId.INVALID_PARAMETER


@pytest.mark.parametrize("number", [1, 8, 10, 11, 12, 14, 16, 0, 99, -3])
def test_read_only_and_unknown_numbers_are_refused(number: int) -> None:
    axis = powered_rig().axis
    assert write_parameter(axis, number, 1.0) is McErrorId.INVALID_PARAMETER_NUMBER


def test_software_limits_can_be_moved_and_switched_off() -> None:
    rig = powered_rig()
    axis = rig.axis
    assert write_parameter(axis, P.SW_LIMIT_POS, 20.0) is McErrorId.NONE
    assert axis.move_absolute(30.0, 10.0).error_id is McErrorId.TARGET_OUTSIDE_LIMITS
    assert write_parameter(axis, P.SW_LIMIT_POS, -600.0) is McErrorId.INVALID_PARAMETER
    assert write_parameter(axis, P.ENABLE_LIMIT_POS, 0.0) is McErrorId.NONE
    assert axis.move_absolute(30.0, 10.0).busy
    assert write_parameter(axis, P.SW_LIMIT_NEG, float("nan")) is McErrorId.INVALID_PARAMETER


def test_lag_monitoring_off_lets_a_frozen_drive_lag() -> None:
    rig = powered_rig()
    assert write_parameter(rig.axis, P.ENABLE_POS_LAG_MONITORING, 0.0) is McErrorId.NONE
    rig.drive.frozen = True
    move = rig.axis.move_absolute(10.0, 50.0)
    rig.cycle(100)
    assert move.status is CommandStatus.DONE
    assert rig.axis.state is AxisState.STANDSTILL
    assert write_parameter(rig.axis, P.MAX_POSITION_LAG, 1.0) is McErrorId.NONE
    assert write_parameter(rig.axis, P.ENABLE_POS_LAG_MONITORING, 1.0) is McErrorId.NONE
    rig.cycle()
    assert rig.axis.error_id is McErrorId.FOLLOWING_ERROR


def _bound(rig: AxisRig, cls: type, **inputs: object) -> object:
    block = cls(cls.__name__, {"Axis": "x"})
    block.bind_axis(rig.axis)
    for key, value in inputs.items():
        setattr(block, key, value)
    rig.blocks.append(block)
    return block


def test_the_blocks() -> None:
    rig = powered_rig()
    write = _bound(rig, MC_WriteParameter, Execute=True, ParameterNumber=13, Value=400.0)
    read = _bound(rig, MC_ReadParameter, Enable=True, ParameterNumber=13)
    wrong = _bound(rig, MC_ReadParameter, Enable=True, ParameterNumber=42)
    refused = _bound(rig, MC_WriteParameter, Execute=True, ParameterNumber=8, Value=1.0)
    rig.cycle()
    assert write.Done and not write.Error  # type: ignore[attr-defined]
    assert read.Valid and read.Value == 400.0  # type: ignore[attr-defined]
    assert wrong.Error and wrong.ErrorID == McErrorId.INVALID_PARAMETER_NUMBER  # type: ignore[attr-defined]
    assert refused.Error and refused.ErrorID == McErrorId.INVALID_PARAMETER_NUMBER  # type: ignore[attr-defined]
