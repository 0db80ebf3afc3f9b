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

from runtime.drivers.cia402.homing import HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.motion.axis_config import AxisConfig, OperatingMode
from runtime.motion.axis_feedback import DINT_MAX, DINT_MIN, AxisFeedback
from runtime.motion.axis_homing import AxisHoming, HomingOutcome
from runtime.motion.axis_reset import AxisReset, ResetOutcome
from runtime.motion.axis_supervision import AxisSupervision, drive_faulted
from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.command_limits import capped_limits
from runtime.motion.direction import velocity_sign
from runtime.motion.drive_mode import ModeEvent, ProfilePositionMode, ProfileVelocityMode
from runtime.motion.error_ids import McErrorId
from runtime.motion.profile_mode import PpProfile
from runtime.motion.scurve import point_to_point, stop_move, velocity_move
from runtime.motion.state_diagram import AxisEvent, AxisState, next_state
from runtime.motion.trajectory import Kinematics, Trajectory
from runtime.motion.velocity_mode import PvCommand
from runtime.process_image import Quality

S = AxisState
E = AxisEvent
_AT_REST = Kinematics(0.0, 0.0, 0.0)


class McAxis:
    """The PLCopen state diagram and csp set-point generation of one drive.

    Composed of :class:`AxisFeedback` (scaling, actual position and velocity),
    :class:`AxisSupervision` (drive faults, software limits, following error),
    :class:`AxisHoming`, :class:`AxisReset` and, in a profile mode, :class:`ProfilePositionMode` or
    :class:`ProfileVelocityMode` (the drive runs the motion). The commands and the
    state diagram are here.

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
        # The mode as a plain flag: read several times every cycle.
        self._csp = config.mode is OperatingMode.CSP
        self.cold_start()

    def cold_start(self) -> None:
        """Back to the state at start: Disabled, no homing offset, the YAML's limits
        (the PLC's cold reset; the blocks keep this same axis)."""
        config = self.config
        self.limits = config.limits()
        """The application limits of every command (``MC_WriteParameter`` lowers them
        within the system limits, ``config.limits()``)."""
        self.supervision = AxisSupervision(config)
        """Software limits and following-error window (``MC_WriteParameter``)."""
        self._feedback = AxisFeedback(config.counts_per_unit)
        self._homing = AxisHoming(config, self.drive)
        self.state = S.DISABLED
        self.error_id = McErrorId.NONE
        """The axis error (``MC_ReadAxisError.AxisErrorID``), NONE outside ErrorStop."""
        self.setpoint = _AT_REST
        """The last set-point sent (units), its velocity and acceleration."""
        self.power_requested = False
        self.power_waited_s = 0.0
        """How long power has been requested without Operation enabled, s."""
        self._trajectory: Trajectory | None = None
        self._t_s = 0.0
        self._command: MotionCommand | None = None
        self._target = 0.0
        self._reset = AxisReset(config.reset_timeout_s)
        rate = self._feedback.counts_rate
        self._mode: ProfilePositionMode | ProfileVelocityMode | None = None
        """The drive's profile mode (None: csp, the axis generates the set-points)."""
        if config.mode is OperatingMode.PP:
            self._mode = ProfilePositionMode()
        elif config.mode is OperatingMode.PV:
            self._mode = ProfileVelocityMode(rate(config.acceleration),
                                             rate(config.deceleration))
        self._last_cycle: int | None = None

    # ------------------------------------------------------------------ reading

    @property
    def actual_position(self) -> float:
        """Actual position, units (drive counts scaled, homing offset applied)."""
        return self._feedback.actual_position

    @property
    def actual_velocity(self) -> float:
        """Actual velocity, units/s (from the change of the actual position)."""
        return self._feedback.actual_velocity

    @property
    def powered(self) -> bool:
        """The drive is in Operation enabled (``MC_Power.Status``)."""
        return bool(self.drive.operation_enabled.value)

    @property
    def power_timed_out(self) -> bool:
        """Power was requested longer than the power timeout without the drive enabling."""
        return self.power_waited_s > self.config.power_timeout_s

    @property
    def drive_homing_status(self) -> HomingStatus:
        """Where the drive's own homing is (IDLE without drive homing)."""
        return self._homing.status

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
        return self._reset.request(next_state(self.state, E.RESET) is None,
                                   self.state is S.ERROR_STOP)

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
        if self._mode is not None and not self._mode.velocity_moves:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        sign = velocity_sign(direction, self.setpoint.velocity)
        if not (math.isfinite(velocity) and velocity >= 0.0) or sign is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = capped_limits(self.limits, self.limits.velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        commanded = sign * min(velocity, limits.velocity)
        mode = self._mode
        if isinstance(mode, ProfileVelocityMode):
            command = self._take_over(kind, E.CONTINUOUS_MOVE, None)
            rate = self._feedback.counts_rate
            mode.start(PvCommand(round(commanded * self.config.counts_per_unit),
                                 rate(limits.acceleration), rate(limits.deceleration)))
            return command
        trajectory = velocity_move(self.setpoint, commanded, limits)
        return self._take_over(kind, E.CONTINUOUS_MOVE, trajectory)

    def halt(self, deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_Halt``: stop at ``deceleration``; another move may take over."""
        kind = CommandKind.HALT
        if next_state(self.state, E.DISCRETE_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        limits = capped_limits(self.limits, self.limits.velocity, 0.0, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if self._mode is not None:
            command = self._take_over(kind, E.DISCRETE_MOVE, None)
            self._mode.stop(self._feedback.counts_rate(limits.deceleration))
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
        limits = capped_limits(self.limits, self.limits.velocity, 0.0, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if self._mode is not None:
            command = self._take_over(kind, E.STOP, None)
            self._mode.stop(self._feedback.counts_rate(limits.deceleration))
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
        if not self._feedback.coordinate_ok(position):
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
        if not self._feedback.coordinate_ok(position):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        command = self._take_over(kind, E.HOME, None)
        self._homing.start(position)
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
        self._feedback.read(int(self.drive.position_actual.value), dt_s,
                            self._homing.plausible_speed(self.state, dt_s))
        self._supervise()
        self._advance_reset(dt_s)
        self._power(dt_s)
        self._advance_motion(dt_s)
        self._write_outputs()

    def _supervise(self) -> None:
        if self.state is S.ERROR_STOP:
            if self._trajectory is not None and not self.powered:
                self._trajectory = None  # the drive no longer follows a stop ramp
            return
        sup = self.supervision
        found = sup.drive_error(self.drive, enabled=self.state is not S.DISABLED)
        if found is not None:
            self._error(*found)
        elif self.state is S.DISABLED or self._homing.drive_moves_itself(self.state):
            return  # the drive's homing: no set-point to follow, bit 13 is its error
        elif sup.following_error(self.drive, self._csp, self.actual_position):
            self._error(McErrorId.FOLLOWING_ERROR, ramp=True)

    def _advance_reset(self, dt_s: float) -> None:
        if not self._reset.pending:
            return
        at_rest = self._trajectory is None or self._trajectory.finished(self._t_s)
        ready = at_rest and not drive_faulted(self.drive)
        if self._reset.advance(self.state is S.ERROR_STOP, ready, dt_s) is ResetOutcome.RESET:
            self._fire(E.RESET)
            self.error_id = McErrorId.NONE
            self._trajectory = None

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
            self._stand_at_actual()
            self._fire(E.POWER_ON)

    def _advance_motion(self, dt_s: float) -> None:
        state = self.state
        if self._mode is not None:
            self._advance_profile_mode(self._mode, dt_s)
            return
        if state is S.DISABLED or (state is S.ERROR_STOP and self._trajectory is None):
            # Not commanding: the set-point follows the drive, so power-on never jumps.
            self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
            self._trajectory = None
            return
        if self._homing.drive_moves_itself(state):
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
        if state is S.CONTINUOUS_MOTION and self.supervision.passes_limit(sample,
                                                                         self.limits):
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

    def _advance_profile_mode(self, mode: ProfilePositionMode | ProfileVelocityMode,
                              dt_s: float) -> None:
        """``mode: pp`` or ``pv``: the set-point follows the drive; the handshake of the
        command; in pv a software limit ahead stops the axis."""
        state = self.state
        counts = int(self.drive.position_actual.value)
        self.setpoint = mode.follow(self.actual_position, self.actual_velocity)
        if state is S.DISABLED or (state is S.ERROR_STOP and mode.idle):
            mode.stand(counts)
            return
        if self._homing.drive_moves_itself(state):
            mode.stand(counts)
            if state is S.HOMING:
                self._advance_drive_homing()
            return
        if state is S.HOMING:
            mode.stand(counts)
            self._finish_homing()
            return
        event = mode.step(self.drive, counts, self.actual_velocity == 0.0)
        if event is ModeEvent.TIMEOUT and state is not S.ERROR_STOP:
            self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
            return
        command = self._command
        if state is S.CONTINUOUS_MOTION and mode.velocity_moves \
                and self.supervision.velocity_passes_limit(
                    self.actual_position, self.actual_velocity, dt_s,
                    self.limits.deceleration):
            self._error(McErrorId.SOFTWARE_LIMIT, ramp=True)
        elif event is ModeEvent.REACHED and state is S.DISCRETE_MOTION:
            self._end_command(aborted=False)
            self._fire(E.MOTION_DONE)
        elif event is ModeEvent.REACHED and state is S.CONTINUOUS_MOTION and command:
            command.in_velocity = True
        elif state is S.STOPPING and mode.idle:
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
        position = self._homing.position
        self._homing.position = None
        if position is not None:
            self._shift(position - self.actual_position)
        self._end_command(aborted=False)
        self._fire(E.HOMING_DONE)

    def _advance_drive_homing(self) -> None:
        homing = self._homing
        outcome = homing.advance()
        if outcome is HomingOutcome.UNDER_WAY:
            return
        if outcome is HomingOutcome.FAILED:
            self._error(McErrorId.HOMING_FAILED, ramp=False)
            return
        position = homing.position if homing.position is not None else 0.0
        # The drive's home (its position actual = the home offset) reads ``position``.
        self._feedback.home_at(homing.home_counts(), position,
                               int(self.drive.position_actual.value))
        self._stand_at_actual()
        self._end_command(aborted=False)
        self._fire(E.HOMING_DONE)

    def _stand_at_actual(self) -> None:
        """The set-point and the target where the drive is; no lag history."""
        self.setpoint = Kinematics(self.actual_position, 0.0, 0.0)
        self._target = self.actual_position
        self.supervision.sent.clear()

    def _write_outputs(self) -> None:
        d = self.drive
        d.enable.value = self.power_requested
        d.homing_start.value = self._homing.by_drive and self.state is S.HOMING
        d.fault_reset.value = self._reset.take_pulse()
        if self._mode is not None:
            self._mode.write(d, self.power_requested)
        else:
            commanding = self.state is not S.DISABLED and (
                self.state is not S.ERROR_STOP or self._trajectory is not None)
            d.target_position.value = (self._feedback.target_counts(self.setpoint.position)
                                       if commanding else int(d.position_actual.value))
        self.supervision.sent.append(self.setpoint.position)

    # ------------------------------------------------------------------ helpers

    def _discrete(self, kind: CommandKind, target: float, velocity: float,
                  acceleration: float, deceleration: float, jerk: float) -> MotionCommand:
        if next_state(self.state, E.DISCRETE_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if self._mode is not None and not self._mode.discrete_moves:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        if not math.isfinite(target):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = capped_limits(self.limits, velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        fb = self._feedback
        counts = fb.counts(target)
        if not (self.supervision.within(target) and DINT_MIN <= counts <= DINT_MAX):
            return MotionCommand.refused(kind, McErrorId.TARGET_OUTSIDE_LIMITS)
        # Exactly on a count: the last set-point is then the target count itself.
        target = (round(counts) - fb.offset_counts) / fb.counts_per_unit
        if isinstance(self._mode, ProfilePositionMode):
            command = self._take_over(kind, E.DISCRETE_MOVE, None)
            rate = fb.counts_rate
            self._mode.start(round(counts), PpProfile(
                rate(limits.velocity), rate(limits.acceleration), rate(limits.deceleration)))
            self._target = target
            return command
        command = self._take_over(kind, E.DISCRETE_MOVE,
                                  point_to_point(self.setpoint, target, limits))
        self._target = target
        return command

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
        self._homing.position = None
        if command is None:
            return
        if aborted:
            command.abort()
        else:
            command.finish()

    def _error(self, error_id: McErrorId, ramp: bool) -> None:
        command = self._command
        self._command = None
        self._homing.position = None
        if command is not None:
            command.fail(error_id)
        self.error_id = error_id
        self._fire(E.ERROR)
        if self._mode is not None:
            self._trajectory = None
            if ramp and self.powered:
                self._mode.stop(self._feedback.counts_rate(self.limits.deceleration))
            else:
                self._mode.stand(int(self.drive.position_actual.value))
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

    def _shift(self, delta: float) -> None:
        """Move the coordinates by ``delta`` units: positions read ``delta`` more."""
        self._feedback.shift(delta)
        s = self.setpoint
        self.setpoint = Kinematics(s.position + delta, s.velocity, s.acceleration)
        self._target += delta
        self.supervision.shift(delta)
