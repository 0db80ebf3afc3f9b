"""A PLCopen axis over one CiA 402 drive's process-image variables.

The axis never talks to a bus: it reads the drive's role variables
(:class:`runtime.drivers.cia402.roles.DriveVariables`) that the driver (the CANopen
master or the Modbus drives) latched, and writes ``enable``, ``fault_reset`` and, in
cyclic synchronous position, ``target_position``, which the driver publishes. One
:meth:`McAxis.cycle` per task cycle, after the latch and before the blocks; the blocks
then give commands (:meth:`McAxis.move_absolute`, ...), which are planned at once from
the last set-point and sent from the next cycle on.

Errors go to ErrorStop in the cycle their input was latched: the drive in Fault, the
drive's supervision reporting a fault (lost communication, enable refused), the drive
leaving Operation enabled while powered, position feedback of BAD quality, a following
error beyond the window or reported by the drive (statusword bit 13 in csp), a velocity
move about to pass a software limit. An error
the drive itself did not cause (following error, software limit) stops the set-point
at the axis's deceleration; otherwise the set-point follows the actual position.
"""

from __future__ import annotations

import math
from collections import deque

from runtime.drivers.cia402.homing import HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import FOLLOWING_ERROR_BIT, Cia402State
from runtime.motion.axis_config import AxisConfig, HomingMethod, OperatingMode
from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.direction import Direction
from runtime.motion.error_ids import McErrorId
from runtime.motion.profile_mode import (
    PpEvent,
    PpPhase,
    PpProfile,
    ProfilePositionHandshake,
)
from runtime.motion.scurve import (
    MoveLimits,
    point_to_point,
    stop_distance,
    stop_move,
    velocity_move,
)
from runtime.motion.state_diagram import AxisEvent, AxisState, next_state
from runtime.motion.trajectory import Kinematics, Trajectory
from runtime.motion.velocity_mode import (
    ProfileVelocityCommands,
    PvCommand,
    PvEvent,
    PvPhase,
)
from runtime.process_image import Quality

S = AxisState
E = AxisEvent
_DRIVE_FAULT_CODES = (Cia402State.FAULT.value, Cia402State.FAULT_REACTION_ACTIVE.value)
_FOLLOWING_ERROR_BIT = int(FOLLOWING_ERROR_BIT)
"""Statusword bit 13 as a plain int (an IntFlag operation costs the cycle)."""
_DINT_MIN = -(2**31)
_DINT_MAX = 2**31 - 1
_EXACT_COUNTS = 2.0**52
_AT_REST = Kinematics(0.0, 0.0, 0.0)


class McAxis:
    """The PLCopen state diagram and csp set-point generation of one drive.

    Parameters
    ----------
    name
        Axis name (the ``axes:`` key).
    drive
        The drive's role variables.
    config
        Scaling, limits and supervision.
    """

    def __init__(self, name: str, drive: DriveVariables, config: AxisConfig) -> None:
        self.name = name
        self.drive = drive
        self.config = config
        # The mode and the homing, as plain flags: read several times every cycle.
        self._csp = config.mode is OperatingMode.CSP
        self._pp_mode = config.mode is OperatingMode.PP
        self._pv_mode = config.mode is OperatingMode.PV
        self._drive_homed = config.homing is HomingMethod.DRIVE
        self.cold_start()

    def cold_start(self) -> None:
        """Back to the state at start: Disabled, no homing offset, the YAML's limits
        (the PLC's cold reset; the blocks keep this same axis)."""
        config = self.config
        self.limits = config.limits()
        """The application limits of every command (``MC_WriteParameter`` lowers them
        within the system limits, ``config.limits()``)."""
        self.sw_limit_neg = config.position_min
        self.sw_limit_pos = config.position_max
        """Software position limits, units (in force while enabled)."""
        self.sw_limit_neg_enabled = math.isfinite(config.position_min)
        self.sw_limit_pos_enabled = math.isfinite(config.position_max)
        self.max_position_lag = config.following_error_window
        """Following-error window, units (in force while lag monitoring is on)."""
        self.lag_monitoring = config.following_error_window > 0.0
        self.state = S.DISABLED
        self.error_id = McErrorId.NONE
        """The axis error (``MC_ReadAxisError.AxisErrorID``), NONE outside ErrorStop."""
        self.actual_position = 0.0
        """Actual position, units (drive counts scaled, homing offset applied)."""
        self.actual_velocity = 0.0
        """Actual velocity, units/s (from the change of the actual position)."""
        self.setpoint = _AT_REST
        """The last set-point sent (units), its velocity and acceleration."""
        self.power_requested = False
        self.power_waited_s = 0.0
        """How long power has been requested without Operation enabled, s."""
        self._offset_counts = 0.0
        self._previous_counts: int | None = None
        self._trajectory: Trajectory | None = None
        self._t_s = 0.0
        self._command: MotionCommand | None = None
        self._target = 0.0
        self._reset: MotionCommand | None = None
        self._reset_waited_s = 0.0
        self._fault_reset_pulse = False
        self._home_position: float | None = None
        self._drive_homing_seen = False
        self._pp = ProfilePositionHandshake()
        """The set-point handshake in profile position (``mode: pp``)."""
        self._pv = ProfileVelocityCommands(PvCommand(
            0, self._counts_rate(config.acceleration), self._counts_rate(config.deceleration)))
        """The commands in profile velocity (``mode: pv``)."""
        self._sent: deque[float] = deque(maxlen=config.feedback_delay_cycles)
        self._last_cycle: int | None = None

    # ------------------------------------------------------------------ reading

    @property
    def powered(self) -> bool:
        """The drive is in Operation enabled (``MC_Power.Status``)."""
        return bool(self.drive.operation_enabled.value)

    @property
    def power_timed_out(self) -> bool:
        """Power was requested longer than the power timeout without the drive enabling."""
        return self.power_waited_s > self.config.power_timeout_s

    @property
    def position_min(self) -> float:
        """The negative software limit in force, units (-inf: none)."""
        return self.sw_limit_neg if self.sw_limit_neg_enabled else -math.inf

    @property
    def position_max(self) -> float:
        """The positive software limit in force, units (inf: none)."""
        return self.sw_limit_pos if self.sw_limit_pos_enabled else math.inf

    @property
    def following_error_window(self) -> float:
        """The following-error window in force, units (0: off)."""
        return self.max_position_lag if self.lag_monitoring else 0.0

    @property
    def profile_position(self) -> bool:
        """The drive's profile generator runs the moves (``mode: pp``)."""
        return self._pp_mode

    @property
    def profile_velocity(self) -> bool:
        """The drive ramps to the commanded velocity (``mode: pv``)."""
        return self._pv_mode

    @property
    def command(self) -> MotionCommand | None:
        """The command with control of the axis, if any."""
        return self._command

    # ------------------------------------------------------------------ commands

    def request_power(self, enable: bool) -> None:
        """``MC_Power.Enable`` of this cycle (taken at the next :meth:`cycle`)."""
        self.power_requested = enable

    def reset(self) -> MotionCommand:
        """``MC_Reset``: leave ErrorStop (a fault reset is sent to the drive first).

        Outside ErrorStop it completes at once and changes nothing.
        """
        command = MotionCommand(CommandKind.RESET)
        if next_state(self.state, E.RESET) is None:
            command.fail(McErrorId.STATE_REFUSED)
            return command
        if self.state is not S.ERROR_STOP:
            command.finish()
            return command
        if self._reset is not None:
            self._reset.abort()
        self._reset = command
        self._reset_waited_s = 0.0
        self._fault_reset_pulse = True
        return command

    def move_absolute(self, position: float, velocity: float, acceleration: float = 0.0,
                      deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_MoveAbsolute``: to ``position`` (units), at rest."""
        return self._discrete(CommandKind.MOVE_ABSOLUTE, position,
                              velocity, acceleration, deceleration, jerk)

    def move_relative(self, distance: float, velocity: float, acceleration: float = 0.0,
                      deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_MoveRelative``: ``distance`` (units) from the present set-point position."""
        return self._discrete(CommandKind.MOVE_RELATIVE, self.setpoint.position + distance,
                              velocity, acceleration, deceleration, jerk)

    def move_additive(self, distance: float, velocity: float, acceleration: float = 0.0,
                      deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_MoveAdditive``: ``distance`` (units) added to the target of the running
        discrete move, or to the set-point position in other states."""
        base = self._target if self.state is S.DISCRETE_MOTION else self.setpoint.position
        return self._discrete(CommandKind.MOVE_ADDITIVE, base + distance,
                              velocity, acceleration, deceleration, jerk)

    def move_velocity(self, velocity: float, direction: int, acceleration: float = 0.0,
                      deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_MoveVelocity``: run at ``velocity`` (>= 0, units/s) in ``direction``
        (:class:`Direction`); goes on until another command."""
        kind = CommandKind.MOVE_VELOCITY
        if next_state(self.state, E.CONTINUOUS_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if self.profile_position:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        if not (math.isfinite(velocity) and velocity >= 0.0):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if direction == Direction.POSITIVE:
            sign = 1.0
        elif direction == Direction.NEGATIVE:
            sign = -1.0
        elif direction == Direction.CURRENT:
            sign = -1.0 if self.setpoint.velocity < 0.0 else 1.0
        else:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = self._move_limits(self.limits.velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        commanded = sign * min(velocity, limits.velocity)
        if self.profile_velocity:
            command = self._take_over(kind, E.CONTINUOUS_MOVE, None)
            self._pv.start(PvCommand(round(commanded * self.config.counts_per_unit),
                                     self._counts_rate(limits.acceleration),
                                     self._counts_rate(limits.deceleration)))
            return command
        trajectory = velocity_move(self.setpoint, commanded, limits)
        return self._take_over(kind, E.CONTINUOUS_MOVE, trajectory)

    def halt(self, deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_Halt``: stop at ``deceleration``; another move may take over."""
        kind = CommandKind.HALT
        if next_state(self.state, E.DISCRETE_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        limits = self._move_limits(self.limits.velocity, 0.0, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if self.profile_position:
            command = self._take_over(kind, E.DISCRETE_MOVE, None)
            self._pp.halt(self._counts_rate(limits.deceleration))
            return command
        if self.profile_velocity:
            command = self._take_over(kind, E.DISCRETE_MOVE, None)
            self._pv.start(self._pv_stop(limits.deceleration))
            return command
        trajectory = stop_move(self.setpoint, limits)
        command = self._take_over(kind, E.DISCRETE_MOVE, trajectory)
        self._target = trajectory.end.position
        return command

    def stop(self, deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_Stop``: stop at ``deceleration`` and refuse motion while the stop is held
        (:meth:`release_stop`)."""
        kind = CommandKind.STOP
        if next_state(self.state, E.STOP) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        limits = self._move_limits(self.limits.velocity, 0.0, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if self.profile_position:
            command = self._take_over(kind, E.STOP, None)
            self._pp.halt(self._counts_rate(limits.deceleration))
        elif self.profile_velocity:
            command = self._take_over(kind, E.STOP, None)
            self._pv.start(self._pv_stop(limits.deceleration))
        else:
            command = self._take_over(kind, E.STOP, stop_move(self.setpoint, limits))
        command.held = True
        return command

    def release_stop(self, command: MotionCommand) -> None:
        """``MC_Stop.Execute`` fell: once stopped the axis goes to Standstill."""
        command.held = False

    def set_position(self, position: float, relative: bool = False) -> MotionCommand:
        """``MC_SetPosition``: the axis's coordinates move so that the present position
        reads ``position`` (or moves by it when ``relative``); nothing moves."""
        kind = CommandKind.SET_POSITION
        if next_state(self.state, E.SET_POSITION) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if not self._coordinate_ok(position):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        self._shift(position if relative else position - self.actual_position)
        command = MotionCommand(kind)
        command.finish()
        return command

    def home(self, position: float) -> MotionCommand:
        """``MC_Home``: with set-position homing the axis stands at ``position`` after
        the next cycle, in Homing until then; with the drive's homing (mode 6) it stays
        in Homing until the drive's procedure is done, and its home reads
        ``position``."""
        kind = CommandKind.HOME
        if next_state(self.state, E.HOME) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if not self._coordinate_ok(position):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        command = self._take_over(kind, E.HOME, None)
        self._home_position = position
        self._drive_homing_seen = False
        return command

    # ------------------------------------------------------------------ the cycle

    def cycle(self, cycle: int, dt_s: float) -> None:
        """One task cycle, after the drivers' latch: feedback, supervision, reset,
        power, the next set-point, the drive's outputs.

        Parameters
        ----------
        cycle
            The task's cycle number (a gap means the PLC left RUN in between).
        dt_s
            The task interval, s.
        """
        gap = self._last_cycle is not None and cycle > self._last_cycle + 1
        if gap and self.state is not S.ERROR_STOP:
            # Not called for some cycles: the PLC left RUN and the outputs took their
            # safe values (drive disabled). Start from Disabled, keeping an ErrorStop.
            self._end_command(aborted=True)
            self._fire(E.POWER_OFF)
        self._last_cycle = cycle
        self._feedback(dt_s)
        self._supervise()
        self._advance_reset(dt_s)
        self._power(dt_s)
        self._advance_motion(dt_s)
        self._write_outputs()

    def _feedback(self, dt_s: float) -> None:
        counts = int(self.drive.position_actual.value)
        previous = self._previous_counts
        self._previous_counts = counts
        cpu = self.config.counts_per_unit
        self.actual_velocity = 0.0 if previous is None else (counts - previous) / cpu / dt_s
        self.actual_position = (counts - self._offset_counts) / cpu
        if self._drive_homed and self.state is S.HOMING:
            homing = self.config.drive_homing
            plausible = max(homing.switch_speed, homing.zero_speed) + homing.acceleration * dt_s
            if abs(self.actual_velocity) > 2.0 * plausible:
                # The drive set its position to the home offset (CiA 402 homing): a
                # jump of its counts, not a motion.
                self.actual_velocity = 0.0

    def _supervise(self) -> None:
        if self.state is S.ERROR_STOP:
            if self._trajectory is not None and not self.powered:
                self._trajectory = None  # the drive no longer follows a stop ramp
            return
        d = self.drive
        if int(d.state.value) in _DRIVE_FAULT_CODES:
            self._error(McErrorId.DRIVE_FAULT, ramp=False)
        elif bool(d.fault.value):
            self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
        elif self.state is S.DISABLED:
            return
        elif d.position_actual.quality is Quality.BAD:
            self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
        elif not self.powered:
            self._error(McErrorId.DRIVE_DISABLED, ramp=False)
        elif self._drive_moves_itself():
            return  # the drive's homing: no set-point to follow, bit 13 is its error
        elif (self._csp and self._following_error_exceeded()) \
                or self._drive_following_error():
            self._error(McErrorId.FOLLOWING_ERROR, ramp=True)

    @property
    def drive_homing_status(self) -> HomingStatus:
        """Where the drive's own homing is (IDLE without drive homing)."""
        if self.config.homing is not HomingMethod.DRIVE:
            return HomingStatus.IDLE
        try:
            return HomingStatus(int(self.drive.homing_status.value or 0))
        except ValueError:
            return HomingStatus.ERROR

    def _drive_moves_itself(self) -> bool:
        """In Homing by the drive, or after it while the drive is still in homing mode
        (an interrupted procedure going back to the cyclic mode)."""
        if not self._drive_homed:
            return False
        return self.state is S.HOMING or self.drive_homing_status in (
            HomingStatus.SWITCHING_MODE, HomingStatus.IN_PROGRESS)

    def _drive_following_error(self) -> bool:
        """The drive's own following error: statusword bit 13 in csp."""
        return bool(int(self.drive.statusword.value) & _FOLLOWING_ERROR_BIT)

    def _following_error_exceeded(self) -> bool:
        window = self.following_error_window
        sent = self._sent
        if window <= 0.0 or len(sent) < self.config.feedback_delay_cycles:
            return False
        # The oldest set-point kept is the one the latched position answers.
        return abs(sent[0] - self.actual_position) > window

    def _advance_reset(self, dt_s: float) -> None:
        command = self._reset
        if command is None:
            return
        if self.state is not S.ERROR_STOP:
            command.finish()
            self._reset = None
            return
        self._reset_waited_s += dt_s
        d = self.drive
        drive_ok = int(d.state.value) not in _DRIVE_FAULT_CODES and not bool(d.fault.value)
        at_rest = self._trajectory is None or self._trajectory.finished(self._t_s)
        if drive_ok and at_rest:
            self._fire(E.RESET)
            self.error_id = McErrorId.NONE
            self._trajectory = None
            command.finish()
            self._reset = None
        elif self._reset_waited_s > self.config.reset_timeout_s:
            command.fail(McErrorId.RESET_FAILED)
            self._reset = None

    def _power(self, dt_s: float) -> None:
        enabled = self.powered
        if self.power_requested and not enabled:
            self.power_waited_s += dt_s
        else:
            self.power_waited_s = 0.0
        if self.state is S.ERROR_STOP:
            return
        if not self.power_requested:
            if self.state is not S.DISABLED:
                self._end_command(aborted=True)
                self._fire(E.POWER_OFF)
            return
        if (self.state is S.DISABLED and enabled
                and self.drive.position_actual.quality is not Quality.BAD):
            self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
            self._target = self.actual_position
            self._sent.clear()
            self._fire(E.POWER_ON)

    def _advance_motion(self, dt_s: float) -> None:
        state = self.state
        if self._pp_mode:
            self._advance_profile_position()
            return
        if self._pv_mode:
            self._advance_profile_velocity(dt_s)
            return
        if state is S.DISABLED or (state is S.ERROR_STOP and self._trajectory is None):
            # Not commanding: the set-point follows the drive, so power-on never jumps.
            self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
            self._trajectory = None
            return
        if self._drive_moves_itself():
            # The drive moves on its own: the set-point follows it, so that it stands
            # where the drive is when the cyclic mode is back.
            self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
            self._trajectory = None
            if state is S.HOMING:
                self._advance_drive_homing()
            return
        if state is S.HOMING:
            self._finish_homing()
            return
        trajectory = self._trajectory
        if trajectory is None:
            if state is S.STOPPING:
                if self._command is not None:
                    self._command.finish()  # at rest (after the drive's own stop)
                self._release_if_stopped()
            return
        self._t_s += dt_s
        sample = trajectory.sample(self._t_s)
        if state is S.CONTINUOUS_MOTION and self._passes_limit(sample):
            # Stop from the last set-point, whose own stop stayed inside the limits.
            self._error(McErrorId.SOFTWARE_LIMIT, ramp=True)
            if self._trajectory is not None:
                self._t_s = dt_s
                self.setpoint = self._trajectory.sample(dt_s)
            return
        self.setpoint = sample
        if not trajectory.finished(self._t_s):
            return
        command = self._command
        if state is S.DISCRETE_MOTION:
            self._trajectory = None
            self._end_command(aborted=False)
            self._fire(E.MOTION_DONE)
        elif state is S.CONTINUOUS_MOTION and command is not None:
            command.in_velocity = True
        elif state is S.STOPPING:
            if command is not None:
                command.finish()  # Done; the axis stays in Stopping while it is held
            self._release_if_stopped()

    def _release_if_stopped(self) -> None:
        command = self._command
        if command is None or not command.held:
            self._trajectory = None
            self._command = None
            self._fire(E.STOP_RELEASED)

    def _finish_homing(self) -> None:
        position = self._home_position
        self._home_position = None
        if position is not None:
            self._shift(position - self.actual_position)
        self._end_command(aborted=False)
        self._fire(E.HOMING_DONE)

    def _advance_profile_position(self) -> None:
        """``mode: pp``: the set-point follows the drive; the handshake of the command."""
        state = self.state
        counts = int(self.drive.position_actual.value)
        self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
        pp = self._pp
        if state is S.DISABLED or (state is S.ERROR_STOP and pp.phase is PpPhase.IDLE):
            pp.stand(counts)
            return
        if self._drive_moves_itself():
            pp.stand(counts)
            if state is S.HOMING:
                self._advance_drive_homing()
            return
        if state is S.HOMING:
            pp.stand(counts)
            self._finish_homing()
            return
        event = pp.step(int(self.drive.statusword.value or 0),
                        bool(self.drive.profile_ready.value), counts,
                        self.actual_velocity == 0.0)
        if event is PpEvent.TIMEOUT and state is not S.ERROR_STOP:
            self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
            return
        command = self._command
        if event is PpEvent.REACHED and state is S.DISCRETE_MOTION:
            self._end_command(aborted=False)
            self._fire(E.MOTION_DONE)
        elif state is S.STOPPING and pp.phase is PpPhase.IDLE:
            if command is not None:
                command.finish()  # Done; the axis stays in Stopping while it is held
            self._release_if_stopped()

    def _advance_profile_velocity(self, dt_s: float) -> None:
        """``mode: pv``: the set-point follows the drive; the command's progress; a
        software limit ahead stops the axis."""
        state = self.state
        self.setpoint = Kinematics(self.actual_position, self.actual_velocity, 0.0)
        pv = self._pv
        if state is S.DISABLED or (state is S.ERROR_STOP and pv.phase is PvPhase.IDLE):
            pv.stand()
            return
        if self._drive_moves_itself():
            pv.stand()
            if state is S.HOMING:
                self._advance_drive_homing()
            return
        if state is S.HOMING:
            pv.stand()
            self._finish_homing()
            return
        event = pv.step(int(self.drive.statusword.value or 0),
                        bool(self.drive.profile_ready.value))
        if event is PvEvent.TIMEOUT and state is not S.ERROR_STOP:
            self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
            return
        command = self._command
        if state is S.CONTINUOUS_MOTION and self._pv_passes_limit(dt_s):
            self._error(McErrorId.SOFTWARE_LIMIT, ramp=True)
        elif event is PvEvent.REACHED and state is S.DISCRETE_MOTION:
            self._end_command(aborted=False)
            self._fire(E.MOTION_DONE)
        elif event is PvEvent.REACHED and state is S.CONTINUOUS_MOTION and command:
            command.in_velocity = True
        elif state is S.STOPPING and pv.phase is PvPhase.IDLE:
            if command is not None:
                command.finish()  # Done; the axis stays in Stopping while it is held
            self._release_if_stopped()

    def _pv_passes_limit(self, dt_s: float) -> bool:
        """Stopping from the present velocity at the deceleration, after the cycles the
        command takes to reach the drive, would pass a software limit."""
        v = self.actual_velocity
        reach = v * dt_s * (2 + self.config.feedback_delay_cycles)
        stop_at = self.actual_position + reach + v * abs(v) / (2.0 * self.limits.deceleration)
        return not self.position_min <= stop_at <= self.position_max

    def _pv_stop(self, deceleration: float) -> PvCommand:
        """Velocity 0 at ``deceleration`` (units/s^2)."""
        return PvCommand(0, self._pv.command.acceleration or 1,
                         self._counts_rate(deceleration))

    def _counts_rate(self, per_unit: float) -> int:
        """A velocity, acceleration or deceleration (> 0, units) in whole drive counts
        (at least 1), for the drive's profile objects."""
        return max(1, round(per_unit * abs(self.config.counts_per_unit)))

    def _advance_drive_homing(self) -> None:
        status = self.drive_homing_status
        if status in (HomingStatus.SWITCHING_MODE, HomingStatus.IN_PROGRESS):
            self._drive_homing_seen = True
            return
        if not self._drive_homing_seen:
            return  # the request has not reached the driver yet (an old outcome)
        if status is not HomingStatus.ATTAINED:
            self._error(McErrorId.HOMING_FAILED, ramp=False)
            return
        position = self._home_position if self._home_position is not None else 0.0
        cpu = self.config.counts_per_unit
        home_counts = self.config.drive_homing.setup(cpu).home_offset_counts
        # The drive's home (its position actual = the home offset) reads ``position``.
        self._offset_counts = home_counts - position * cpu
        self.actual_position = (int(self.drive.position_actual.value)
                                - self._offset_counts) / cpu
        self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
        self._target = self.actual_position
        self._sent.clear()
        self._end_command(aborted=False)
        self._fire(E.HOMING_DONE)

    def _passes_limit(self, sample: Kinematics) -> bool:
        stop_at = sample.position + stop_distance(sample, self.limits.deceleration,
                                                  self.limits.jerk)
        return not self.position_min <= stop_at <= self.position_max

    def _write_outputs(self) -> None:
        d = self.drive
        d.enable.value = self.power_requested
        d.homing_start.value = self._drive_homed and self.state is S.HOMING
        d.fault_reset.value = self._fault_reset_pulse
        self._fault_reset_pulse = False
        if self._pv_mode:
            pv = self._pv
            d.target_position.value = int(d.position_actual.value)
            d.control_bits.value = 0
            d.target_velocity.value = pv.command.velocity if self.power_requested else 0
            d.profile_acceleration.value = pv.command.acceleration
            d.profile_deceleration.value = pv.command.deceleration
            self._sent.append(self.setpoint.position)
            return
        if self._pp_mode:
            pp = self._pp
            d.target_position.value = pp.target_counts
            d.control_bits.value = pp.bits
            d.profile_velocity.value = pp.profile.velocity
            d.profile_acceleration.value = pp.profile.acceleration
            d.profile_deceleration.value = pp.profile.deceleration
            self._sent.append(self.setpoint.position)
            return
        commanding = self.state is not S.DISABLED and (
            self.state is not S.ERROR_STOP or self._trajectory is not None)
        if commanding:
            counts = self.setpoint.position * self.config.counts_per_unit + self._offset_counts
            target = min(max(round(counts), _DINT_MIN), _DINT_MAX)
        else:
            target = int(d.position_actual.value)
        d.target_position.value = target
        self._sent.append(self.setpoint.position)

    # ------------------------------------------------------------------ helpers

    def _discrete(self, kind: CommandKind, target: float, velocity: float,
                  acceleration: float, deceleration: float, jerk: float) -> MotionCommand:
        if next_state(self.state, E.DISCRETE_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if self.profile_velocity:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        if not math.isfinite(target):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = self._move_limits(velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        cpu = self.config.counts_per_unit
        counts = target * cpu + self._offset_counts
        if not (self.position_min <= target <= self.position_max
                and _DINT_MIN <= counts <= _DINT_MAX):
            return MotionCommand.refused(kind, McErrorId.TARGET_OUTSIDE_LIMITS)
        # Exactly on a count: the last set-point is then the target count itself.
        target = (round(counts) - self._offset_counts) / cpu
        if self.profile_position:
            command = self._take_over(kind, E.DISCRETE_MOVE, None)
            self._pp.start(round(counts), PpProfile(
                self._counts_rate(limits.velocity), self._counts_rate(limits.acceleration),
                self._counts_rate(limits.deceleration)))
            self._target = target
            return command
        command = self._take_over(kind, E.DISCRETE_MOVE,
                                  point_to_point(self.setpoint, target, limits))
        self._target = target
        return command

    def _move_limits(self, velocity: float, acceleration: float, deceleration: float,
                     jerk: float) -> MoveLimits | None:
        """The command's limits, each capped by the axis's; 0 (for all but the
        velocity) means the axis limit. None when a value is not allowed."""
        axis = self.limits
        values = []
        for given, cap, zero_ok in ((velocity, axis.velocity, False),
                                    (acceleration, axis.acceleration, True),
                                    (deceleration, axis.deceleration, True),
                                    (jerk, axis.jerk, True)):
            if not math.isfinite(given) or given < 0.0 or (given == 0.0 and not zero_ok):
                return None
            values.append(cap if given == 0.0 else min(given, cap))
        return MoveLimits(*values)

    def _take_over(self, kind: CommandKind, event: AxisEvent,
                   trajectory: Trajectory | None) -> MotionCommand:
        """Give the axis to a new command (BufferMode Aborting)."""
        self._end_command(aborted=True)
        self._fire(event)
        command = MotionCommand(kind, active=True)
        self._command = command
        self._trajectory = trajectory
        self._t_s = 0.0
        return command

    def _end_command(self, aborted: bool) -> None:
        command = self._command
        self._command = None
        self._home_position = None
        if command is None:
            return
        if aborted:
            command.abort()
        else:
            command.finish()

    def _error(self, error_id: McErrorId, ramp: bool) -> None:
        command = self._command
        self._command = None
        self._home_position = None
        if command is not None:
            command.fail(error_id)
        self.error_id = error_id
        self._fire(E.ERROR)
        if self.profile_position:
            self._trajectory = None
            if ramp and self.powered:
                self._pp.halt(self._counts_rate(self.limits.deceleration))
            else:
                self._pp.stand(int(self.drive.position_actual.value))
        elif self.profile_velocity:
            self._trajectory = None
            if ramp and self.powered:
                self._pv.start(self._pv_stop(self.limits.deceleration))
            else:
                self._pv.stand()
        elif ramp and self.powered:
            self._trajectory = stop_move(self.setpoint, self.limits)
            self._t_s = 0.0
        else:
            self._trajectory = None

    def _fire(self, event: AxisEvent) -> None:
        """Take the transition of ``event``; the callers checked that it is allowed."""
        new = next_state(self.state, event)
        if new is None:
            raise RuntimeError(f"axis {self.name}: {event.value} in {self.state.name} is "
                               "not in the state diagram")
        self.state = new

    def _coordinate_ok(self, position: float) -> bool:
        """A position the coordinates may be shifted to: finite, and within the counts
        a float holds exactly (so the homing offset never loses whole counts)."""
        return math.isfinite(position) and abs(position * self.config.counts_per_unit) \
            <= _EXACT_COUNTS

    def _shift(self, delta: float) -> None:
        """Move the coordinates by ``delta`` units: positions read ``delta`` more."""
        self._offset_counts -= delta * self.config.counts_per_unit
        self.actual_position += delta
        s = self.setpoint
        self.setpoint = Kinematics(s.position + delta, s.velocity, s.acceleration)
        self._target += delta
        for k in range(len(self._sent)):
            self._sent[k] += delta
