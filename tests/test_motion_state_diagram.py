"""The PLCopen Part 1 state diagram: every (state, event) pair, allowed or refused.

The expected diagram is written out here a second time, row by row, from the PLCopen
figure (not derived from the module's table), so that a wrong entry in either fails.
"""

from __future__ import annotations

import itertools

import pytest

from runtime.motion.state_diagram import TRANSITIONS, AxisEvent, AxisState, next_state

S = AxisState
E = AxisEvent
_ = None  # refused

# Columns: the events in this order.
COLUMNS = (E.POWER_ON, E.POWER_OFF, E.HOME, E.DISCRETE_MOVE, E.CONTINUOUS_MOVE, E.STOP,
           E.SET_POSITION, E.RESET, E.HOMING_DONE, E.MOTION_DONE, E.STOP_RELEASED, E.ERROR)
D, SS, H, DM, CM, ST, ES = (S.DISABLED, S.STANDSTILL, S.HOMING, S.DISCRETE_MOTION,
                            S.CONTINUOUS_MOTION, S.STOPPING, S.ERROR_STOP)
EXPECTED: dict[AxisState, tuple[AxisState | None, ...]] = {
    #      on  off home disc cont stop setp reset hdone mdone srel  error
    D:  (SS, D,  _,   _,   _,   _,   D,   D,    _,    _,    _,    ES),
    SS: (SS, D,  H,   DM,  CM,  ST,  SS,  SS,   _,    _,    _,    ES),
    H:  (H,  D,  _,   _,   _,   ST,  _,   _,    SS,   _,    _,    ES),
    DM: (DM, D,  _,   DM,  CM,  ST,  _,   _,    _,    SS,   _,    ES),
    CM: (CM, D,  _,   DM,  CM,  ST,  _,   _,    _,    _,    _,    ES),
    ST: (ST, D,  _,   _,   _,   ST,  _,   _,    _,    _,    SS,   ES),
    ES: (ES, ES, _,   _,   _,   _,   _,   D,    _,    _,    _,    ES),
}

ALLOWED = [(s, e, row[i]) for s, row in EXPECTED.items()
           for i, e in enumerate(COLUMNS) if row[i] is not None]
REFUSED = [(s, e) for s, row in EXPECTED.items()
           for i, e in enumerate(COLUMNS) if row[i] is None]


def test_the_expected_table_covers_every_pair() -> None:
    assert set(EXPECTED) == set(AxisState)
    assert set(COLUMNS) == set(AxisEvent)
    assert len(ALLOWED) + len(REFUSED) == len(AxisState) * len(AxisEvent)


@pytest.mark.parametrize(("state", "event", "target"), ALLOWED,
                         ids=[f"{s.name}-{e.name}" for s, e, _t in ALLOWED])
def test_allowed_transition(state: AxisState, event: AxisEvent, target: AxisState) -> None:
    assert next_state(state, event) is target


@pytest.mark.parametrize(("state", "event"), REFUSED,
                         ids=[f"{s.name}-{e.name}" for s, e in REFUSED])
def test_refused_transition(state: AxisState, event: AxisEvent) -> None:
    assert next_state(state, event) is None


def test_the_module_table_has_nothing_more() -> None:
    pairs = set(itertools.product(AxisState, AxisEvent))
    allowed = {(s, e) for s, e, _t in ALLOWED}
    assert set(TRANSITIONS) == allowed
    assert set(TRANSITIONS) <= pairs


def test_only_reset_leaves_error_stop() -> None:
    leaving = [e for e in AxisEvent if next_state(S.ERROR_STOP, e) not in (None, S.ERROR_STOP)]
    assert leaving == [E.RESET]


def test_every_state_reaches_error_stop_on_an_error() -> None:
    assert all(next_state(s, E.ERROR) is S.ERROR_STOP for s in AxisState)
