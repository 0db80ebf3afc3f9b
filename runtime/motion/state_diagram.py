"""The PLCopen Motion Control Part 1 axis state diagram: states, events, transitions.

The table is the whole diagram: a pair (state, event) that is not in it is refused,
and the command that caused the event is an error of its block (never a silent
no-op). Events are either commands of the blocks (``MC_Power``, ``MC_MoveAbsolute``,
...) or what the axis itself detects (a move done, an error).
"""

from __future__ import annotations

from enum import Enum


class AxisState(Enum):
    """States of a PLCopen axis (the value is the ``MC_ReadStatus`` code)."""

    DISABLED = 0
    STANDSTILL = 1
    HOMING = 2
    DISCRETE_MOTION = 3
    CONTINUOUS_MOTION = 4
    STOPPING = 5
    ERROR_STOP = 6


# The states as module constants, for the code that compares states every cycle (the
# axis and its motion): an enum member read through its class (``AxisState.HOMING``)
# costs several times a global name on Python 3.11.
DISABLED = AxisState.DISABLED
STANDSTILL = AxisState.STANDSTILL
HOMING = AxisState.HOMING
DISCRETE_MOTION = AxisState.DISCRETE_MOTION
CONTINUOUS_MOTION = AxisState.CONTINUOUS_MOTION
STOPPING = AxisState.STOPPING
ERROR_STOP = AxisState.ERROR_STOP


class AxisEvent(Enum):
    """What moves an axis from one state to another."""

    POWER_ON = "power_on"
    """``MC_Power.Enable`` is TRUE and the drive reports its power stage on."""
    POWER_OFF = "power_off"
    """``MC_Power.Enable`` is FALSE."""
    HOME = "home"
    """``MC_Home`` executed."""
    DISCRETE_MOVE = "discrete_move"
    """``MC_MoveAbsolute``, ``MC_MoveRelative``, ``MC_MoveAdditive`` or ``MC_Halt``."""
    CONTINUOUS_MOVE = "continuous_move"
    """``MC_MoveVelocity``."""
    STOP = "stop"
    """``MC_Stop`` executed."""
    SET_POSITION = "set_position"
    """``MC_SetPosition`` executed (changes the coordinates, not the state)."""
    RESET = "reset"
    """``MC_Reset`` in ErrorStop, once the axis is at rest and the drive fault cleared."""
    HOMING_DONE = "homing_done"
    MOTION_DONE = "motion_done"
    """A discrete move reached its target (or a halt its rest)."""
    STOP_RELEASED = "stop_released"
    """The stop ramp is done and ``MC_Stop.Execute`` is FALSE."""
    ERROR = "error"
    """A drive fault, a lost drive, a following error or a software limit."""


S = AxisState
E = AxisEvent

_MOVING = (S.DISCRETE_MOTION, S.CONTINUOUS_MOTION)
_POWERED = (S.STANDSTILL, S.HOMING, *_MOVING, S.STOPPING)

TRANSITIONS: dict[tuple[AxisState, AxisEvent], AxisState] = {
    # Disabled: only power on; reset and set position are allowed and change nothing.
    (S.DISABLED, E.POWER_ON): S.STANDSTILL,
    (S.DISABLED, E.POWER_OFF): S.DISABLED,
    (S.DISABLED, E.RESET): S.DISABLED,
    (S.DISABLED, E.SET_POSITION): S.DISABLED,
    # Standstill: every command.
    (S.STANDSTILL, E.HOME): S.HOMING,
    (S.STANDSTILL, E.DISCRETE_MOVE): S.DISCRETE_MOTION,
    (S.STANDSTILL, E.CONTINUOUS_MOVE): S.CONTINUOUS_MOTION,
    (S.STANDSTILL, E.SET_POSITION): S.STANDSTILL,
    (S.STANDSTILL, E.RESET): S.STANDSTILL,
    # Homing: only stop (and power off, error) interrupt it.
    (S.HOMING, E.HOMING_DONE): S.STANDSTILL,
    # A move aborts a move (BufferMode Aborting).
    (S.DISCRETE_MOTION, E.DISCRETE_MOVE): S.DISCRETE_MOTION,
    (S.DISCRETE_MOTION, E.CONTINUOUS_MOVE): S.CONTINUOUS_MOTION,
    (S.DISCRETE_MOTION, E.MOTION_DONE): S.STANDSTILL,
    (S.CONTINUOUS_MOTION, E.DISCRETE_MOVE): S.DISCRETE_MOTION,
    (S.CONTINUOUS_MOTION, E.CONTINUOUS_MOVE): S.CONTINUOUS_MOTION,
    # Stopping: nothing moves the axis until the stop is released.
    (S.STOPPING, E.STOP_RELEASED): S.STANDSTILL,
    # ErrorStop: reset goes to Disabled; MC_Power, still enabled, then powers it on.
    (S.ERROR_STOP, E.RESET): S.DISABLED,
    (S.ERROR_STOP, E.POWER_OFF): S.ERROR_STOP,
    (S.ERROR_STOP, E.POWER_ON): S.ERROR_STOP,
    (S.ERROR_STOP, E.ERROR): S.ERROR_STOP,
    (S.DISABLED, E.ERROR): S.ERROR_STOP,
}
for _state in _POWERED:
    TRANSITIONS[(_state, E.POWER_OFF)] = S.DISABLED
    TRANSITIONS[(_state, E.POWER_ON)] = _state
    TRANSITIONS[(_state, E.STOP)] = S.STOPPING
    TRANSITIONS[(_state, E.ERROR)] = S.ERROR_STOP
for _state in (S.STANDSTILL, *_MOVING):
    TRANSITIONS[(_state, E.DISCRETE_MOVE)] = S.DISCRETE_MOTION
    TRANSITIONS[(_state, E.CONTINUOUS_MOVE)] = S.CONTINUOUS_MOTION


def next_state(state: AxisState, event: AxisEvent) -> AxisState | None:
    """The state ``event`` leads to from ``state``, or None when the diagram refuses it.

    Parameters
    ----------
    state
        The axis's present state.
    event
        A command of a block or what the axis detected.
    """
    return TRANSITIONS.get((state, event))
