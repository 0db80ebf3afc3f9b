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
from runtime.motion.axis_feedback import AxisFeedback
from runtime.motion.axis_homing import AxisHoming, HomingOutcome
from runtime.motion.axis_motion import AxisMotion
from runtime.motion.axis_reset import AxisReset, ResetOutcome
from runtime.motion.axis_supervision import AxisSupervision, drive_faulted
from runtime.motion.command import CommandKind, MotionCommand
from runtime.motion.command_limits import capped_limits
from runtime.motion.direction import velocity_sign
from runtime.motion.drive_mode import ModeEvent
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import (
    CONTINUOUS_MOTION,
    DISABLED,
    DISCRETE_MOTION,
    ERROR_STOP,
    HOMING,
    STOPPING,
    AxisEvent,
    next_state,
)
from runtime.motion.trajectory import Kinematics
from runtime.process_image import Quality

E = AxisEvent

# The mode's events as module constants, as state_diagram's states (the cycle compares
# them every cycle; an enum member read through its class is slow on Python 3.11).
_LIMIT = ModeEvent.LIMIT
_REACHED = ModeEvent.REACHED
_TIMEOUT = ModeEvent.TIMEOUT


class McAxis:
    """The PLCopen state diagram and commands of one axis over its drive.

    Composed of :class:`AxisFeedback` (scaling, actual position and velocity),
    :class:`AxisSupervision` (drive faults, software limits, following error),
    :class:`AxisHoming`, :class:`AxisReset` and :class:`AxisMotion` (the set-points: a
    planned trajectory in csp, the drive's profile mode in pp and pv). The commands and
    the state diagram are here.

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
        self._motion = AxisMotion(config, self._feedback, self.drive)
        self.state = DISABLED
        self.error_id = McErrorId.NONE
        """The axis error (``MC_ReadAxisError.AxisErrorID``), NONE outside ErrorStop."""
        self.power_requested = False
        self.power_waited_s = 0.0
        """How long power has been requested without Operation enabled, s."""
        self._command: MotionCommand | None = None
        self._reset = AxisReset(config.reset_timeout_s)
        self._last_cycle: int | None = None

    # ------------------------------------------------------------------ reading

    @property
    def setpoint(self) -> Kinematics:
        """The last set-point sent (units), its velocity and acceleration."""
        return self._motion.setpoint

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
                                   self.state is ERROR_STOP)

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
        base = (self._motion.target if self.state is DISCRETE_MOTION
                else self._motion.setpoint.position)
        return self._discrete(CommandKind.MOVE_ADDITIVE, base + distance,
                              velocity, acceleration, deceleration, jerk)

    def move_velocity(self, velocity: float, direction: int, acceleration: float = 0.0,
                      deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_MoveVelocity``: run at ``velocity`` (>= 0, units/s) in ``direction``
        (:class:`Direction`); goes on until another command."""
        kind = CommandKind.MOVE_VELOCITY
        if next_state(self.state, E.CONTINUOUS_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if not self._motion.velocity_moves:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        sign = velocity_sign(direction, self.setpoint.velocity)
        if not (math.isfinite(velocity) and velocity >= 0.0) or sign is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = capped_limits(self.limits, self.limits.velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        command = self._take_over(kind, E.CONTINUOUS_MOVE)
        self._motion.start_velocity(sign * min(velocity, limits.velocity), limits)
        return command

    def halt(self, deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_Halt``: stop at ``deceleration``; another move may take over."""
        return self._stop(CommandKind.HALT, E.DISCRETE_MOVE, deceleration, jerk)

    def stop(self, deceleration: float = 0.0, jerk: float = 0.0) -> MotionCommand:
        """``MC_Stop``: stop at ``deceleration`` and refuse motion while the stop is held
        (:meth:`release_stop`)."""
        return self._stop(CommandKind.STOP, E.STOP, deceleration, jerk)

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
        command = self._take_over(kind, E.HOME)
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
        if gap and self.state is not ERROR_STOP:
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
        if self.state is ERROR_STOP:
            motion = self._motion
            if motion.trajectory is not None and not self.powered:
                motion.trajectory = None  # the drive no longer follows a stop ramp
            return
        sup = self.supervision
        found = sup.drive_error(self.drive, enabled=self.state is not DISABLED)
        if found is not None:
            self._error(*found)
        elif self.state is DISABLED or self._homing.drive_moves_itself(self.state):
            return  # the drive's homing: no set-point to follow, bit 13 is its error
        elif sup.following_error(self.drive, self._csp, self.actual_position):
            self._error(McErrorId.FOLLOWING_ERROR, ramp=True)

    def _advance_reset(self, dt_s: float) -> None:
        if not self._reset.pending:
            return
        ready = self._motion.at_rest and not drive_faulted(self.drive)
        if self._reset.advance(self.state is ERROR_STOP, ready, dt_s) is ResetOutcome.RESET:
            self._fire(E.RESET)
            self.error_id = McErrorId.NONE
            self._motion.trajectory = None

    def _power(self, dt_s: float) -> None:
        enabled = self.powered
        if self.power_requested and not enabled:
            self.power_waited_s += dt_s
        else:
            self.power_waited_s = 0.0
        if self.state is ERROR_STOP:
            return
        if not self.power_requested:
            if self.state is not DISABLED:
                self._end_command(aborted=True)
                self._fire(E.POWER_OFF)
            return
        if (self.state is DISABLED and enabled
                and self.drive.position_actual.quality is not Quality.BAD):
            self._stand_at_actual()
            self._fire(E.POWER_ON)

    def _advance_motion(self, dt_s: float) -> None:
        state = self.state
        motion = self._motion
        if state is DISABLED or (state is ERROR_STOP and motion.idle):
            motion.stand()
            return
        if self._homing.drive_moves_itself(state):
            # The drive moves on its own: the set-point follows it, so that it stands
            # where the drive is when the cyclic mode is back.
            motion.stand()
            if state is HOMING:
                self._advance_drive_homing()
            return
        if state is HOMING:
            motion.hold()
            self._finish_homing()
            return
        event = motion.step(state, dt_s, self.supervision, self.limits)
        if event is _TIMEOUT:
            if state is not ERROR_STOP:
                self._error(McErrorId.DRIVE_NOT_READY, ramp=False)
            return
        if event is _LIMIT:
            self._error(McErrorId.SOFTWARE_LIMIT, ramp=True)
            motion.restart_stop(dt_s)
            return
        command = self._command
        if event is _REACHED and state is DISCRETE_MOTION:
            self._end_command(aborted=False)
            self._fire(E.MOTION_DONE)
        elif event is _REACHED and state is CONTINUOUS_MOTION:
            if command is not None:
                command.in_velocity = True
        elif state is STOPPING and motion.stopped(event):
            if command is not None:
                command.finish()  # Done; the axis stays in Stopping while it is held
            if command is None or not command.held:
                motion.trajectory = None
                self._command = None
                self._fire(E.STOP_RELEASED)

    def _finish_homing(self) -> None:
        position = self._homing.position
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
        homing.home(self._feedback)
        self._stand_at_actual()
        self._end_command(aborted=False)
        self._fire(E.HOMING_DONE)

    def _stand_at_actual(self) -> None:
        """The set-point and the target where the drive is; no lag history."""
        self._motion.stand_at(self.actual_position)
        self.supervision.sent.clear()

    def _write_outputs(self) -> None:
        d = self.drive
        d.enable.value = self.power_requested
        d.homing_start.value = self._homing.by_drive and self.state is HOMING
        d.fault_reset.value = self._reset.take_pulse()
        motion = self._motion
        motion.write(self.power_requested, self.state)
        self.supervision.sent.append(motion.setpoint.position)

    # ------------------------------------------------------------------ helpers

    def _discrete(self, kind: CommandKind, target: float, velocity: float,
                  acceleration: float, deceleration: float, jerk: float) -> MotionCommand:
        if next_state(self.state, E.DISCRETE_MOVE) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        if not self._motion.discrete_moves:
            return MotionCommand.refused(kind, McErrorId.MODE_REFUSED)
        if not math.isfinite(target):
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        limits = capped_limits(self.limits, velocity, acceleration, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        if not (self.supervision.within(target) and self._feedback.in_dint(target)):
            return MotionCommand.refused(kind, McErrorId.TARGET_OUTSIDE_LIMITS)
        command = self._take_over(kind, E.DISCRETE_MOVE)
        self._motion.start_move(target, limits)
        return command

    def _stop(self, kind: CommandKind, event: AxisEvent, deceleration: float,
              jerk: float) -> MotionCommand:
        """``MC_Halt`` (``event`` DISCRETE_MOVE: the stop's end is the target) or
        ``MC_Stop`` (STOP: held until released)."""
        if next_state(self.state, event) is None:
            return MotionCommand.refused(kind, McErrorId.STATE_REFUSED)
        limits = capped_limits(self.limits, self.limits.velocity, 0.0, deceleration, jerk)
        if limits is None:
            return MotionCommand.refused(kind, McErrorId.INVALID_PARAMETER)
        command = self._take_over(kind, event)
        self._motion.stop(limits, aim=event is E.DISCRETE_MOVE)
        command.held = event is E.STOP
        return command

    def _take_over(self, kind: CommandKind, event: AxisEvent) -> MotionCommand:
        """Give the axis to a new command (BufferMode Aborting), nothing planned yet."""
        self._end_command(aborted=True)
        self._fire(event)
        command = MotionCommand(kind, active=True)
        self._command = command
        self._motion.drop()
        return command

    def _end_command(self, aborted: bool, error_id: McErrorId | None = None) -> None:
        """The command in control ends: done, aborted, or failed with ``error_id``."""
        command = self._command
        self._command = None
        self._homing.position = None
        if command is None:
            return
        if error_id is not None:
            command.fail(error_id)
        elif aborted:
            command.abort()
        else:
            command.finish()

    def _error(self, error_id: McErrorId, ramp: bool) -> None:
        self._end_command(aborted=True, error_id=error_id)
        self.error_id = error_id
        self._fire(E.ERROR)
        self._motion.stop_on_error(ramp and self.powered, self.limits)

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
        self._motion.shift(delta)
        self.supervision.shift(delta)
