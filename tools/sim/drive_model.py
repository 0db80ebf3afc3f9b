"""A simulated CiA 402 drive, free of any bus: state machine, statusword, CSP follower.

The bus layer (CANopen, Modbus) feeds controlwords and targets in, calls
:meth:`Cia402DriveModel.advance` once per SYNC (or per exchange) with the period, and
reads the statusword, the position and the emergency codes out. No wall clock: time
advances only by the ``dt_s`` given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.drivers.cia402.controlword import (
    Command,
    ControlBit,
    decode_command,
    is_fault_reset_edge,
)
from runtime.drivers.cia402.state import (
    FOLLOWING_ERROR_BIT,
    TARGET_FOLLOWED_BIT,
    Cia402State,
    StatusBit,
    state_statusword_bits,
)
from runtime.drivers.cia402.transitions import Transition, commanded_transition
from tools.sim.drive_homing import (
    HOMING_MODE,
    HomeSwitch,
    HomingParameters,
    HomingPhase,
    HomingProcedure,
)
from tools.sim.drive_profiles import (
    PP_MODE,
    PV_MODE,
    Motion,
    ProfileParameters,
    ProfilePosition,
    ProfileVelocity,
)

S = Cia402State
CSP_MODE = 8
SUPPORTED_MODES = (PP_MODE, PV_MODE, HOMING_MODE, CSP_MODE)
_HOMING_START = ControlBit.OPERATION_MODE_SPECIFIC_4
FOLLOWING_ERROR_CODE = 0x8611
ERROR_RESET_CODE = 0x0000

# Quick-stop option codes (0x605A) after which the drive leaves QUICK_STOP_ACTIVE for
# SWITCH_ON_DISABLED once stopped (transition 12); 5..8 stay in QUICK_STOP_ACTIVE.
_QS_TO_SWITCH_ON_DISABLED = {0, 1, 2, 3, 4}


@dataclass
class DriveLimits:
    """Limits and supervision parameters of a simulated drive.

    Attributes
    ----------
    max_velocity_counts_s
        Speed limit of the CSP follower (counts/s).
    max_acceleration_counts_s2
        Acceleration limit of the CSP follower (counts/s^2).
    quick_stop_deceleration_counts_s2
        Deceleration in quick stop and fault reaction (counts/s^2).
    following_error_window_counts
        |demand - actual| above this, for longer than the timeout, is a following error.
    following_error_timeout_s
        How long the window may be exceeded (s).
    quick_stop_option
        0x605A quick stop option code.
    min_position_counts, max_position_counts
        Software position limits (0x607D); targets beyond them are clamped and
        statusword bit 11 (internal limit active) is set.
    """

    max_velocity_counts_s: float = 500_000.0
    max_acceleration_counts_s2: float = 5_000_000.0
    quick_stop_deceleration_counts_s2: float = 10_000_000.0
    following_error_window_counts: float = 20_000.0
    following_error_timeout_s: float = 0.02
    quick_stop_option: int = 2
    min_position_counts: int = -(2**31)
    max_position_counts: int = 2**31 - 1


def _error_register(code: int) -> int:
    """0x1001 bits for an error code: generic plus the class bit of CiA 301."""
    if code == ERROR_RESET_CODE:
        return 0
    register = 0x01
    top = code >> 12
    register |= {0x2: 0x02, 0x3: 0x04, 0x4: 0x08}.get(top, 0)
    if code & 0xFF00 == 0x8100:
        register |= 0x10
    if top in (0x8, 0x7, 0x5):
        register |= 0x20
    if top == 0xF or code & 0xFF00 == 0xFF00:
        register |= 0x80
    return register


class Cia402DriveModel:
    """Drive side of CiA 402: transitions, statusword, CSP motion, faults.

    Parameters
    ----------
    limits
        Motion limits and supervision parameters; may be changed between steps.
    position_counts
        Initial actual position (counts).
    """

    def __init__(self, limits: DriveLimits | None = None, position_counts: float = 0.0,
                 home_switch: HomeSwitch | None = None) -> None:
        self.limits = limits or DriveLimits()
        self.homing = HomingProcedure(HomingParameters(), home_switch)
        """Homing mode (6): its parameters (0x6098, 0x6099, 0x609A, 0x607C) and the
        home switch of the simulated winch (None: none wired)."""
        self.profile = ProfileParameters()
        """0x6081, 0x607F, 0x6083, 0x6084 of the profile modes."""
        self.pp = ProfilePosition(self.profile)
        """Profile position mode (1)."""
        self.pv = ProfileVelocity(self.profile)
        """Profile velocity mode (3); its target velocity is 0x60FF."""
        self.state = S.NOT_READY_TO_SWITCH_ON
        self.position_counts = float(position_counts)
        self.velocity_counts_s = 0.0
        self.acceleration_counts_s2 = 0.0
        self.target_counts = round(position_counts)
        self.demand_counts = float(position_counts)
        self.mode_requested = 0
        self.mode_display = 0
        self.controlword = 0
        self.error_code = 0
        self.error_register = 0
        self.following_error_counts = 0.0
        self.last_transition: Transition | None = None
        self.refuse_enable = False
        """Fault injection: ignore the commands that lead to OPERATION_ENABLED."""
        self.silent = False
        """Fault injection for the bus layer: send nothing at all."""
        self._fe_time_s = 0.0
        self._fe_flag = False
        self._limit_flag = False
        self._inject_fe = False
        self._emcy: list[tuple[int, int]] = []

    # --------------------------------------------------------------- inputs

    def reset(self) -> None:
        """Power-on / NMT reset-node: back to NOT_READY_TO_SWITCH_ON, faults cleared."""
        self.state = S.NOT_READY_TO_SWITCH_ON
        self.velocity_counts_s = 0.0
        self.controlword = 0
        self.error_code = 0
        self.error_register = 0
        self._fe_flag = False
        self._fe_time_s = 0.0
        self._inject_fe = False
        self.mode_requested = 0
        self.mode_display = 0
        self.target_counts = round(self.position_counts)

    def set_mode(self, mode: int) -> None:
        """Write 0x6060; profile position (1), profile velocity (3), homing (6) and CSP
        (8) are supported, others leave the display at its value. A mode change stops
        a homing procedure and drops a profile set-point; CSP starts from where the
        motor stands."""
        self.mode_requested = mode
        if mode not in SUPPORTED_MODES or mode == self.mode_display:
            return
        self.mode_display = mode
        self.homing.phase = HomingPhase.IDLE
        self.pp.reset(self.position_counts)
        self.demand_counts = self.position_counts
        self.target_counts = round(self.position_counts)
        self._fe_time_s = 0.0

    def set_target_velocity(self, velocity_counts_s: int) -> None:
        """Write 0x60FF (profile velocity mode), counts/s."""
        self.pv.target_velocity = float(velocity_counts_s)

    def set_target(self, target_counts: int) -> None:
        """Write 0x607A (applied on the next :meth:`advance`)."""
        self.target_counts = int(target_counts)

    def apply_controlword(self, word: int) -> Transition | None:
        """Write 0x6040 and run the commanded transition, if any.

        Returns
        -------
        Transition or None
            The transition taken (None when the command leaves the state unchanged).
        """
        previous, self.controlword = self.controlword, word & 0xFFFF
        if self.state is S.OPERATION_ENABLED and self.mode_display == PP_MODE:
            self.pp.controlword(word, self.target_counts, self.position_counts,
                                self.velocity_counts_s)
        elif self.state is S.OPERATION_ENABLED and self.mode_display == PV_MODE:
            self.pv.controlword(word)
        if self.mode_display == HOMING_MODE and self.state is S.OPERATION_ENABLED:
            if word & _HOMING_START and not previous & _HOMING_START:
                self._shift(self.homing.start(self.position_counts))
            elif previous & _HOMING_START and not word & _HOMING_START:
                self.homing.interrupt()
        taken: Transition | None = None
        if self.state is S.FAULT:
            if is_fault_reset_edge(previous, word):
                taken = commanded_transition(S.FAULT, Command.FAULT_RESET)
                self.error_code = 0
                self.error_register = 0
                self._fe_flag = False
                self._emcy.append((ERROR_RESET_CODE, 0))
        elif self.state not in (S.NOT_READY_TO_SWITCH_ON, S.FAULT_REACTION_ACTIVE):
            taken = commanded_transition(self.state, decode_command(word))
            if taken is not None and taken.target is S.OPERATION_ENABLED and self.refuse_enable:
                taken = None
        if taken is not None:
            self._enter(taken.target)
            self.last_transition = taken
        return taken

    def _enter(self, state: Cia402State) -> None:
        if state is not S.OPERATION_ENABLED:
            self.homing.phase = HomingPhase.IDLE  # a procedure ends with the enable
        elif self.state is not S.OPERATION_ENABLED:
            # Enabled anew: no set-point of the profile position mode yet.
            self.pp.reset(self.position_counts)
        if state is S.OPERATION_ENABLED and self.state is not S.OPERATION_ENABLED:
            # CSP starts from where the motor stands, as real drives do on enable.
            self.demand_counts = self.position_counts
            self._fe_time_s = 0.0
        if state in (S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON, S.SWITCHED_ON):
            self.velocity_counts_s = 0.0  # brake engaged
        self.state = state

    # --------------------------------------------------------------- fault injection

    def inject_fault(self, error_code: int) -> None:
        """Start the fault reaction with ``error_code`` (an EMCY is queued)."""
        if self.state in (S.FAULT, S.FAULT_REACTION_ACTIVE):
            return
        self.homing.phase = HomingPhase.IDLE
        self.error_code = error_code & 0xFFFF
        self.error_register = _error_register(self.error_code)
        self._emcy.append((self.error_code, self.error_register))
        self.state = S.FAULT_REACTION_ACTIVE
        self.last_transition = None

    def inject_following_error(self) -> None:
        """Make the next :meth:`advance` detect a following error."""
        self._inject_fe = True

    def take_emcy(self) -> list[tuple[int, int]]:
        """Emergency (error code, error register) pairs queued since the last call."""
        out, self._emcy = self._emcy, []
        return out

    @property
    def torque_actual_permille(self) -> int:
        """0x6077 torque actual value (per mille of rated torque): the simulated motor
        needs rated torque for the maximum acceleration, none at constant speed."""
        a_max = self.limits.max_acceleration_counts_s2
        ratio = self.acceleration_counts_s2 / a_max if a_max > 0 else 0.0
        return round(max(-1.0, min(1.0, ratio)) * 1000)

    # --------------------------------------------------------------- time

    def advance(self, dt_s: float) -> None:
        """Advance by one period: internal transitions, motion, supervision.

        Parameters
        ----------
        dt_s
            Period (s), normally the SYNC period.
        """
        if dt_s <= 0:
            raise ValueError(f"expected a positive period, found {dt_s} s")
        lim = self.limits
        self._limit_flag = False
        if self.state is S.NOT_READY_TO_SWITCH_ON:
            self.state = S.SWITCH_ON_DISABLED  # transition 1: self-test done
        elif self.state is S.OPERATION_ENABLED and self.mode_display == HOMING_MODE:
            self._home(dt_s)
        elif self.state is S.OPERATION_ENABLED and self.mode_display in (PP_MODE, PV_MODE):
            self._profile(dt_s)
        elif self.state is S.OPERATION_ENABLED:
            self._follow(dt_s)
        elif self.state is S.QUICK_STOP_ACTIVE:
            if self._brake(dt_s, lim.quick_stop_deceleration_counts_s2) and \
                    lim.quick_stop_option in _QS_TO_SWITCH_ON_DISABLED:
                self._enter(S.SWITCH_ON_DISABLED)
        elif self.state is S.FAULT_REACTION_ACTIVE and self._brake(
                dt_s, lim.quick_stop_deceleration_counts_s2):
            self.state = S.FAULT  # transition 14
        if self.state is S.OPERATION_ENABLED:
            self._supervise(dt_s)

    def _brake(self, dt_s: float, decel: float) -> bool:
        v = self.velocity_counts_s
        dv = decel * dt_s
        v_new = 0.0 if abs(v) <= dv else v - math.copysign(dv, v)
        self.position_counts += 0.5 * (v + v_new) * dt_s
        self.velocity_counts_s = v_new
        self.acceleration_counts_s2 = (v_new - v) / dt_s
        return v_new == 0.0

    def _home(self, dt_s: float) -> None:
        """One period of homing mode: ramp to the procedure's velocity at the homing
        acceleration; the drive's coordinates shift when the home is found."""
        homing = self.homing
        a = homing.parameters.acceleration_counts_s2
        if not (math.isfinite(a) and a > 0.0):
            a = self.limits.max_acceleration_counts_s2
        v_cmd = homing.commanded_velocity()
        v = self.velocity_counts_s
        v_new = v + min(max(v_cmd - v, -a * dt_s), a * dt_s)
        before = self.position_counts
        self.position_counts += 0.5 * (v + v_new) * dt_s
        self.velocity_counts_s = v_new
        self.acceleration_counts_s2 = (v_new - v) / dt_s
        self._shift(homing.advance(before, self.position_counts, v_new))
        self.demand_counts = self.position_counts

    def _profile(self, dt_s: float) -> None:
        """One period of profile position or profile velocity."""
        m = Motion(self.position_counts, self.velocity_counts_s)
        if self.mode_display == PP_MODE:
            self.pp.advance(m, dt_s)
        else:
            self.pv.advance(m, dt_s)
        self.acceleration_counts_s2 = (m.velocity - self.velocity_counts_s) / dt_s
        self.position_counts, self.velocity_counts_s = m.position, m.velocity
        self.demand_counts = self.position_counts

    def _shift(self, delta_counts: float | None) -> None:
        """Move the drive's coordinates by ``delta_counts`` (homing): every position
        reads that much more, the switch included; the motor does not move."""
        if delta_counts is None:
            return
        self.position_counts += delta_counts
        self.demand_counts += delta_counts
        self.target_counts = round(self.target_counts + delta_counts)
        if self.homing.switch is not None:
            self.homing.switch.edge_counts += delta_counts

    def _follow(self, dt_s: float) -> None:
        lim = self.limits
        target = float(self.target_counts)
        clamped = min(max(target, lim.min_position_counts), lim.max_position_counts)
        self._limit_flag = clamped != target
        if self.mode_display != CSP_MODE:
            # Unsupported mode: hold position.
            self._brake(dt_s, lim.max_acceleration_counts_s2)
            self.demand_counts = self.position_counts
            return
        self.demand_counts = clamped
        err = clamped - self.position_counts
        a = lim.max_acceleration_counts_s2
        v_cmd = err / dt_s
        # Never faster than what still allows stopping at the target.
        v_stop = math.sqrt(2.0 * a * abs(err))
        v_cmd = math.copysign(min(abs(v_cmd), v_stop, lim.max_velocity_counts_s), err)
        dv = min(max(v_cmd - self.velocity_counts_s, -a * dt_s), a * dt_s)
        # Explicit step: a target within the limits is reached in one period, as a CSP
        # drive interpolating between SYNCs does.
        self.velocity_counts_s += dv
        self.acceleration_counts_s2 = dv / dt_s
        self.position_counts += self.velocity_counts_s * dt_s

    def _supervise(self, dt_s: float) -> None:
        lim = self.limits
        self.following_error_counts = self.demand_counts - self.position_counts
        if abs(self.following_error_counts) > lim.following_error_window_counts:
            self._fe_time_s += dt_s
        else:
            self._fe_time_s = 0.0
        if self._inject_fe or self._fe_time_s > lim.following_error_timeout_s + 1e-12:
            self._inject_fe = False
            self._fe_flag = True
            self.inject_fault(FOLLOWING_ERROR_CODE)

    # --------------------------------------------------------------- outputs

    @property
    def position_actual_counts(self) -> int:
        """0x6064: actual position rounded to whole counts."""
        return round(self.position_counts)

    @property
    def velocity_actual_counts_s(self) -> int:
        """0x606C: actual velocity rounded to whole counts/s."""
        return round(self.velocity_counts_s)

    def statusword(self) -> int:
        """0x6041 for the current state and flags."""
        word = state_statusword_bits(self.state) | StatusBit.REMOTE
        if self.state in (S.SWITCHED_ON, S.OPERATION_ENABLED, S.QUICK_STOP_ACTIVE,
                          S.FAULT_REACTION_ACTIVE):
            word |= StatusBit.VOLTAGE_ENABLED
        stopped = self.velocity_counts_s == 0.0
        if self.state is S.OPERATION_ENABLED and self.mode_display == HOMING_MODE:
            # Bits 10, 12 and 13 are the homing mode's (13: homing error).
            return int(word | self.homing.statusword_bits(self.velocity_counts_s)) & 0xFFFF
        if self.state is S.OPERATION_ENABLED and self.mode_display in (PP_MODE, PV_MODE):
            m = Motion(self.position_counts, self.velocity_counts_s)
            mode = self.pp if self.mode_display == PP_MODE else self.pv
            word |= mode.statusword_bits(m)
            if self._limit_flag:
                word |= StatusBit.INTERNAL_LIMIT_ACTIVE
            if self._fe_flag:
                word |= FOLLOWING_ERROR_BIT
            return int(word) & 0xFFFF
        if self.state is S.OPERATION_ENABLED and self.mode_display == CSP_MODE:
            word |= TARGET_FOLLOWED_BIT
        if self.state is S.QUICK_STOP_ACTIVE and stopped:
            word |= StatusBit.TARGET_REACHED
        if self.state is S.OPERATION_ENABLED and stopped and \
                round(self.position_counts) == round(self.demand_counts):
            word |= StatusBit.TARGET_REACHED
        if self._limit_flag:
            word |= StatusBit.INTERNAL_LIMIT_ACTIVE
        if self._fe_flag:
            word |= FOLLOWING_ERROR_BIT
        return int(word) & 0xFFFF
