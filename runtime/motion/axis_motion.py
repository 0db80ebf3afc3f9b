"""The set-points of an axis in its operating mode.

In cyclic synchronous position (``mode: csp``) the axis plans a jerk-limited trajectory
when a command is given and samples it every cycle: the set-point the driver sends. In
profile position and profile velocity (``pp``, ``pv``) the drive runs the motion
(:mod:`runtime.motion.drive_mode`) and the set-point follows the drive. One
:meth:`AxisMotion.step` per cycle says what the motion reached; the PLCopen state
diagram's reaction to it is the axis's (:class:`runtime.motion.axis.McAxis`).
"""

from __future__ import annotations

from runtime.drivers.cia402.roles import DriveVariables
from runtime.motion.axis_config import AxisConfig, OperatingMode
from runtime.motion.axis_feedback import AxisFeedback
from runtime.motion.axis_supervision import AxisSupervision
from runtime.motion.drive_mode import ModeEvent, ProfilePositionMode, ProfileVelocityMode
from runtime.motion.profile_mode import PpProfile
from runtime.motion.scurve import MoveLimits, point_to_point, stop_move, velocity_move
from runtime.motion.state_diagram import (
    CONTINUOUS_MOTION,
    DISABLED,
    DISCRETE_MOTION,
    ERROR_STOP,
    AxisState,
)
from runtime.motion.trajectory import Kinematics, Trajectory
from runtime.motion.velocity_mode import PvCommand

_AT_REST = Kinematics(0.0, 0.0, 0.0)

# The mode's events as module constants, as state_diagram's states (the cycle compares
# them every cycle; an enum member read through its class is slow on Python 3.11).
_LIMIT = ModeEvent.LIMIT
_NONE = ModeEvent.NONE
_REACHED = ModeEvent.REACHED
_TIMEOUT = ModeEvent.TIMEOUT


class AxisMotion:
    """The set-point of one axis, its planned trajectory (csp) or its drive's profile
    mode (pp, pv).

    Parameters
    ----------
    config
        The axis's mode and ramps.
    feedback
        The axis's scaling and actual position.
    drive
        The drive's role variables.
    """

    def __init__(self, config: AxisConfig, feedback: AxisFeedback,
                 drive: DriveVariables) -> None:
        self._feedback = feedback
        self._drive = drive
        self.setpoint = _AT_REST
        """The last set-point sent (units), its velocity and acceleration."""
        self.target = 0.0
        """Where the present discrete move ends (units)."""
        self.trajectory: Trajectory | None = None
        """The planned motion (csp; always None in a profile mode)."""
        self.t_s = 0.0
        """Time into :attr:`trajectory`, s."""
        rate = feedback.counts_rate
        self.mode: ProfilePositionMode | ProfileVelocityMode | None = None
        """The drive's profile mode (None: csp, the axis generates the set-points)."""
        if config.mode is OperatingMode.PP:
            self.mode = ProfilePositionMode()
        elif config.mode is OperatingMode.PV:
            self.mode = ProfileVelocityMode(rate(config.acceleration),
                                            rate(config.deceleration))

    @property
    def idle(self) -> bool:
        """No motion under way: no trajectory (csp), no command in the drive (pp, pv)."""
        return self.trajectory is None if self.mode is None else self.mode.idle

    @property
    def at_rest(self) -> bool:
        """No trajectory, or one that has ended."""
        return self.trajectory is None or self.trajectory.finished(self.t_s)

    @property
    def velocity_moves(self) -> bool:
        """``MC_MoveVelocity`` is possible in this mode."""
        return self.mode is None or self.mode.velocity_moves

    @property
    def discrete_moves(self) -> bool:
        """``MC_MoveAbsolute``/``Relative``/``Additive`` are possible in this mode."""
        return self.mode is None or self.mode.discrete_moves

    # ------------------------------------------------------------------ commands

    def start_move(self, target: float, limits: MoveLimits) -> None:
        """A discrete move to ``target`` (units), ending on the nearest drive count."""
        fb = self._feedback
        counts = round(fb.counts(target))
        # Exactly on a count: the last set-point is then the target count itself.
        target = (counts - fb.offset_counts) / fb.counts_per_unit
        if isinstance(self.mode, ProfilePositionMode):
            rate = fb.counts_rate
            self.mode.start(counts, PpProfile(
                rate(limits.velocity), rate(limits.acceleration), rate(limits.deceleration)))
        else:
            self._plan(point_to_point(self.setpoint, target, limits))
        self.target = target

    def start_velocity(self, velocity: float, limits: MoveLimits) -> None:
        """A velocity move to ``velocity`` (units/s, signed)."""
        mode = self.mode
        if isinstance(mode, ProfileVelocityMode):
            rate = self._feedback.counts_rate
            mode.start(PvCommand(round(velocity * self._feedback.counts_per_unit),
                                 rate(limits.acceleration), rate(limits.deceleration)))
        else:
            self._plan(velocity_move(self.setpoint, velocity, limits))

    def stop(self, limits: MoveLimits, aim: bool = False) -> None:
        """Stop at ``limits.deceleration``; ``aim``: the stop's end is the new target
        (csp: where the planned stop ends)."""
        if self.mode is not None:
            self.mode.stop(self._feedback.counts_rate(limits.deceleration))
            return
        trajectory = stop_move(self.setpoint, limits)
        self._plan(trajectory)
        if aim:
            self.target = trajectory.end.position

    def stop_on_error(self, ramp: bool, limits: MoveLimits) -> None:
        """An error: stop on a ramp at ``limits.deceleration``, or (not ``ramp``) at
        once where the drive stands."""
        mode = self.mode
        if mode is not None:
            self.trajectory = None
            if ramp:
                mode.stop(self._feedback.counts_rate(limits.deceleration))
            else:
                mode.stand(int(self._drive.position_actual.value))
        elif ramp:
            self._plan(stop_move(self.setpoint, limits))
        else:
            self.trajectory = None

    def drop(self) -> None:
        """No planned motion (a new command plans its own)."""
        self.trajectory = None
        self.t_s = 0.0

    def _plan(self, trajectory: Trajectory) -> None:
        self.trajectory = trajectory
        self.t_s = 0.0

    # ------------------------------------------------------------------ the cycle

    def stand(self) -> None:
        """Not commanding: the set-point follows the drive (so power-on never jumps),
        the mode's target is where the drive stands."""
        fb = self._feedback
        if self.mode is None:
            self.setpoint = Kinematics(fb.actual_position, 0.0, 0.0)
            self.trajectory = None
        else:
            self.setpoint = self.mode.follow(fb.actual_position, fb.actual_velocity)
            self.mode.stand(int(self._drive.position_actual.value))

    def hold(self) -> None:
        """Homing by set-position: a profile mode stands (:meth:`stand`); in csp the
        set-point stays."""
        if self.mode is not None:
            self.stand()

    def step(self, state: AxisState, dt_s: float, supervision: AxisSupervision,
             limits: MoveLimits) -> ModeEvent:
        """One cycle of a commanded motion in ``state``: the next set-point.

        Returns
        -------
        ModeEvent
            REACHED when the move is at its target, the velocity move at its velocity
            or the stop at rest; LIMIT when a velocity move is about to pass a software
            limit (the set-point not moved); TIMEOUT when the drive did not take the
            command in time.
        """
        fb = self._feedback
        mode = self.mode
        if mode is not None:
            self.setpoint = mode.follow(fb.actual_position, fb.actual_velocity)
            d = self._drive
            event = mode.step(d, int(d.position_actual.value), fb.actual_velocity == 0.0)
            if event is _TIMEOUT:
                return event
            if state is CONTINUOUS_MOTION and mode.velocity_moves \
                    and supervision.velocity_passes_limit(
                        fb.actual_position, fb.actual_velocity, dt_s, limits.deceleration):
                return _LIMIT
            return event
        trajectory = self.trajectory
        if trajectory is None:
            return _NONE
        self.t_s += dt_s
        sample = trajectory.sample(self.t_s)
        if state is CONTINUOUS_MOTION and supervision.passes_limit(sample, limits):
            return _LIMIT
        self.setpoint = sample
        if not trajectory.finished(self.t_s):
            return _NONE
        if state is DISCRETE_MOTION:
            self.trajectory = None
        return _REACHED

    def restart_stop(self, dt_s: float) -> None:
        """After a software limit in csp: the stop planned from the last set-point, whose
        own stop stayed inside the limits, sampled one cycle in."""
        if self.trajectory is not None:
            self.t_s = dt_s
            self.setpoint = self.trajectory.sample(dt_s)

    def stopped(self, event: ModeEvent) -> bool:
        """A stop under way has ended (``event``: the cycle's :meth:`step`)."""
        if self.mode is not None:
            return self.mode.idle
        return event is _REACHED or self.trajectory is None

    def write(self, power_requested: bool, state: AxisState) -> None:
        """The drive's target (and in a profile mode its controlword bits and profile)."""
        d = self._drive
        if self.mode is not None:
            self.mode.write(d, power_requested)
            return
        commanding = state is not DISABLED and (
            state is not ERROR_STOP or self.trajectory is not None)
        d.target_position.value = (self._feedback.target_counts(self.setpoint.position)
                                   if commanding else int(d.position_actual.value))

    def stand_at(self, position: float) -> None:
        """The set-point and the target at ``position`` (units), at rest."""
        self.setpoint = Kinematics(position, 0.0, 0.0)
        self.target = position

    def shift(self, delta: float) -> None:
        """The coordinates moved by ``delta`` units."""
        s = self.setpoint
        self.setpoint = Kinematics(s.position + delta, s.velocity, s.acceleration)
        self.target += delta
