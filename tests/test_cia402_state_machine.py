"""CiA 402 state machine: statusword decoding, controlwords, the transition table, the axis."""

from __future__ import annotations

import pytest

from runtime.address import Area
from runtime.drivers.cia402.axis import AxisEventKind, Cia402Axis
from runtime.drivers.cia402.controlword import (
    COMMAND_PATTERNS,
    Command,
    controlword,
    decode_command,
    is_fault_reset_edge,
)
from runtime.drivers.cia402.roles import DriveRole, declare_drive_variables
from runtime.drivers.cia402.state import Cia402State, decode_state, state_statusword_bits
from runtime.drivers.cia402.transitions import COMMANDED_TRANSITIONS, commanded_transition
from runtime.iec_types import IecType
from tools.sim.drive_model import Cia402DriveModel, DriveLimits

S = Cia402State


@pytest.mark.parametrize(("word", "state"), [
    (0x0000, S.NOT_READY_TO_SWITCH_ON), (0x0040, S.SWITCH_ON_DISABLED),
    (0x0060, S.SWITCH_ON_DISABLED), (0x0021, S.READY_TO_SWITCH_ON),
    (0x0023, S.SWITCHED_ON), (0x0027, S.OPERATION_ENABLED), (0x1637, S.OPERATION_ENABLED),
    (0x0007, S.QUICK_STOP_ACTIVE), (0x000F, S.FAULT_REACTION_ACTIVE), (0x0008, S.FAULT),
    (0x0028, S.FAULT), (0x2238, S.FAULT),
])
def test_statusword_decoding(word: int, state: Cia402State) -> None:
    assert decode_state(word) is state


def test_undecodable_statusword_is_none() -> None:
    assert decode_state(0x0001) is None
    assert decode_state(0x0003) is None


@pytest.mark.parametrize("command", list(Command))
def test_controlword_matches_its_documented_pattern(command: Command) -> None:
    mask, value = COMMAND_PATTERNS[command]
    assert controlword(command) & mask == value


def test_controlword_values_and_decoding() -> None:
    assert [controlword(c) for c in (Command.SHUTDOWN, Command.SWITCH_ON,
                                     Command.ENABLE_OPERATION, Command.DISABLE_VOLTAGE,
                                     Command.QUICK_STOP, Command.FAULT_RESET)] == \
        [0x06, 0x07, 0x0F, 0x00, 0x02, 0x80]
    assert decode_command(0x06) is Command.SHUTDOWN
    assert decode_command(0x0E) is Command.SHUTDOWN  # bit 3 is free in shutdown
    assert decode_command(0x07) is Command.SWITCH_ON
    assert decode_command(0x0F) is Command.ENABLE_OPERATION
    assert decode_command(0x0D) is Command.DISABLE_VOLTAGE
    assert decode_command(0x0B) is Command.QUICK_STOP
    assert is_fault_reset_edge(0x00, 0x80)
    assert not is_fault_reset_edge(0x80, 0x80)


def _model_in(state: Cia402State) -> Cia402DriveModel:
    """A drive model brought to ``state`` through documented transitions."""
    m = Cia402DriveModel(DriveLimits())
    m.set_mode(8)
    m.advance(0.01)  # transition 1
    path = {
        S.SWITCH_ON_DISABLED: [],
        S.READY_TO_SWITCH_ON: [0x06],
        S.SWITCHED_ON: [0x06, 0x07],
        S.OPERATION_ENABLED: [0x06, 0x07, 0x0F],
        S.QUICK_STOP_ACTIVE: [0x06, 0x07, 0x0F, 0x02],
    }
    if state is S.FAULT:
        m.inject_fault(0x1000)
        m.advance(0.01)
    else:
        for word in path[state]:
            m.apply_controlword(word)
    assert m.state is state
    return m


@pytest.mark.parametrize("transition", COMMANDED_TRANSITIONS,
                         ids=lambda t: f"{t.number}-{t.source.name}-{t.command.value}")
def test_each_commanded_transition(transition: object) -> None:
    from runtime.drivers.cia402.transitions import Transition
    assert isinstance(transition, Transition)
    m = _model_in(transition.source)
    taken = m.apply_controlword(controlword(transition.command))
    assert taken == transition
    assert m.state is transition.target
    assert decode_state(m.statusword()) is transition.target


def test_internal_transitions_1_12_13_14() -> None:
    m = Cia402DriveModel(DriveLimits())
    assert m.state is S.NOT_READY_TO_SWITCH_ON
    m.advance(0.01)
    assert m.state is S.SWITCH_ON_DISABLED  # 1
    m = _model_in(S.OPERATION_ENABLED)
    m.set_target(100_000)
    m.advance(0.01)
    m.advance(0.01)
    assert m.velocity_counts_s != 0
    m.apply_controlword(0x02)  # 11
    assert m.state is S.QUICK_STOP_ACTIVE
    for _ in range(50):
        m.advance(0.01)
    assert m.state is S.SWITCH_ON_DISABLED  # 12, option code 2
    assert m.velocity_counts_s == 0
    m = _model_in(S.OPERATION_ENABLED)
    m.inject_fault(0x7300)  # 13
    assert m.state is S.FAULT_REACTION_ACTIVE
    assert m.take_emcy() == [(0x7300, 0x21)]
    m.advance(0.01)
    assert m.state is S.FAULT  # 14


def test_commands_without_transition_leave_the_state() -> None:
    assert commanded_transition(S.FAULT, Command.ENABLE_OPERATION) is None
    m = _model_in(S.FAULT)
    m.apply_controlword(0x0F)
    assert m.state is S.FAULT
    m.apply_controlword(0x80)
    assert m.state is S.SWITCH_ON_DISABLED
    m.apply_controlword(0x80)  # no new edge: stays
    m.apply_controlword(0x0F)  # SOD ignores enable operation
    assert m.state is S.SWITCH_ON_DISABLED


def test_refuse_enable_keeps_switched_on() -> None:
    m = _model_in(S.SWITCHED_ON)
    m.refuse_enable = True
    assert m.apply_controlword(0x0F) is None
    assert m.state is S.SWITCHED_ON


def test_csp_follower_respects_velocity_and_acceleration_limits() -> None:
    lim = DriveLimits(max_velocity_counts_s=1000.0, max_acceleration_counts_s2=10_000.0,
                      following_error_window_counts=1e9)
    m = _model_in(S.OPERATION_ENABLED)
    m.limits = lim
    m.set_target(10_000)
    v_prev = 0.0
    for _ in range(300):
        m.advance(0.01)
        assert abs(m.velocity_counts_s) <= 1000.0 + 1e-9
        assert abs(m.velocity_counts_s - v_prev) <= 10_000.0 * 0.01 + 1e-9
        v_prev = m.velocity_counts_s
    assert 2000 < m.position_actual_counts <= 3000  # 3 s at <= 1000 counts/s
    for _ in range(1000):
        m.advance(0.01)
    assert m.position_actual_counts == 10_000
    assert m.velocity_counts_s == 0


def test_following_error_detected_after_window_and_timeout() -> None:
    m = _model_in(S.OPERATION_ENABLED)
    m.limits = DriveLimits(max_velocity_counts_s=1000.0, following_error_window_counts=50.0,
                           following_error_timeout_s=0.02)
    m.set_target(5000)
    m.advance(0.01)
    m.advance(0.01)
    assert m.state is S.OPERATION_ENABLED
    m.advance(0.01)  # window exceeded for 30 ms > 20 ms
    assert m.state is S.FAULT_REACTION_ACTIVE
    assert m.statusword() & (1 << 13)
    m.advance(0.01)
    assert m.state is S.FAULT
    assert m.error_code == 0x8611


# --------------------------------------------------------------------- master-side axis


def _run_axis(axis: Cia402Axis, model: Cia402DriveModel, cycles: int, **req: bool) -> list[int]:
    words = []
    for _ in range(cycles):
        word = axis.step(model.statusword(), **req)
        words.append(word)
        model.apply_controlword(word)
        model.advance(0.01)
    return words


def test_axis_enables_with_one_controlword_per_cycle() -> None:
    axis = Cia402Axis("a")
    m = Cia402DriveModel()
    m.set_mode(8)
    words = _run_axis(axis, m, 6, enable=True)
    assert words == [0x00, 0x06, 0x07, 0x0F, 0x0F, 0x0F]
    assert axis.operation_enabled and m.state is S.OPERATION_ENABLED
    assert axis.take_events() == []
    # Disable: shutdown to READY_TO_SWITCH_ON.
    assert _run_axis(axis, m, 2, enable=False) == [0x06, 0x06]
    assert m.state is S.READY_TO_SWITCH_ON


def test_axis_quick_stop_then_disable_voltage() -> None:
    axis = Cia402Axis("a", quick_stop_hold_cycles=3)
    m = Cia402DriveModel(DriveLimits(quick_stop_option=6))  # 6: stay in QUICK_STOP_ACTIVE
    m.set_mode(8)
    _run_axis(axis, m, 5, enable=True)
    words = _run_axis(axis, m, 4, enable=True, quick_stop=True)
    assert words[0] == 0x02
    assert m.state is S.SWITCH_ON_DISABLED
    assert 0x00 in words[1:]


def test_axis_fault_reset_is_a_rising_edge() -> None:
    axis = Cia402Axis("a")
    m = _model_in(S.FAULT)
    assert axis.step(m.statusword(), enable=True) == 0x00
    events = axis.take_events()
    assert [e.kind for e in events] == [AxisEventKind.DRIVE_FAULT]
    m.apply_controlword(0x00)
    assert axis.step(m.statusword(), enable=True, acknowledge=True) == 0x80
    # Still faulted on the next statusword (drive slow): bit 7 goes low before a new edge.
    assert axis.step(m.statusword(), enable=True) == 0x00
    assert axis.step(m.statusword(), enable=True) == 0x80
    m.apply_controlword(0x00)
    m.apply_controlword(0x80)
    assert m.state is S.SWITCH_ON_DISABLED
    assert axis.step(m.statusword(), enable=True) == 0x06


def test_axis_reports_enable_refused_following_error_and_limit() -> None:
    axis = Cia402Axis("a", enable_timeout_cycles=2)
    m = Cia402DriveModel()
    m.set_mode(8)
    m.refuse_enable = True
    _run_axis(axis, m, 8, enable=True)
    kinds = [e.kind for e in axis.take_events()]
    assert kinds == [AxisEventKind.ENABLE_REFUSED]  # reported once
    oe = 0x0027
    axis2 = Cia402Axis("b")
    axis2.step(oe, enable=True)
    axis2.step(oe | (1 << 11), enable=True)
    axis2.step(oe | (1 << 13), enable=True)
    kinds = [e.kind for e in axis2.take_events()]
    assert kinds == [AxisEventKind.TARGET_UNREACHABLE, AxisEventKind.FOLLOWING_ERROR]


def test_axis_repeats_last_word_without_statusword() -> None:
    axis = Cia402Axis("a")
    assert axis.step(0x0040, enable=True) == 0x06
    assert axis.step(None, enable=True) == 0x06


def test_roles_declare_typed_variables() -> None:
    variables = {v.name: v for v in declare_drive_variables("drives", "winch1")}
    assert set(variables) == {f"drives.winch1.{r.value}" for r in DriveRole}
    assert variables["drives.winch1.enable"].area is Area.OUTPUT
    assert variables["drives.winch1.enable"].iec_type is IecType.BOOL
    assert variables["drives.winch1.target_position"].iec_type is IecType.DINT
    assert variables["drives.winch1.target_position"].area is Area.OUTPUT
    assert variables["drives.winch1.position_actual"].area is Area.INPUT
    assert variables["drives.winch1.statusword"].iec_type is IecType.UINT
    assert variables["drives.winch1.state"].iec_type is IecType.INT
    assert variables["drives.winch1.error_code"].iec_type is IecType.UINT
    assert state_statusword_bits(S.OPERATION_ENABLED) == 0x27
