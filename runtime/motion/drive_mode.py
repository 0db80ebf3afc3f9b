"""The profile modes of an axis: the drive's own profile generator runs the motion.

In profile position (``mode: pp``) and profile velocity (``mode: pv``) the axis does
not generate set-points: it hands the command to the drive (the handshakes of
:mod:`runtime.motion.profile_mode` and :mod:`runtime.motion.velocity_mode`) and its
set-point follows the drive. One class per mode, the same methods on both.
"""

from __future__ import annotations

from enum import Enum

from runtime.drivers.cia402.roles import DriveVariables
from runtime.motion.profile_mode import PpEvent, PpPhase, PpProfile, ProfilePositionHandshake
from runtime.motion.trajectory import Kinematics
from runtime.motion.velocity_mode import ProfileVelocityCommands, PvCommand, PvEvent, PvPhase


class ModeEvent(Enum):
    """What one step of a mode's handshake found."""

    NONE = "none"
    REACHED = "reached"
    """At the target (a move), at the velocity (a velocity move) or at rest (a stop)."""
    TIMEOUT = "timeout"
    """The drive did not take the command in time."""
    LIMIT = "limit"
    """A velocity move about to pass a software limit (:mod:`runtime.motion.axis_motion`)."""


_PP_EVENTS = {PpEvent.NONE: ModeEvent.NONE, PpEvent.REACHED: ModeEvent.REACHED,
              PpEvent.TIMEOUT: ModeEvent.TIMEOUT}
_PV_EVENTS = {PvEvent.NONE: ModeEvent.NONE, PvEvent.REACHED: ModeEvent.REACHED,
              PvEvent.TIMEOUT: ModeEvent.TIMEOUT}


class ProfilePositionMode:
    """``mode: pp``: discrete moves by the drive's set-point handshake."""

    velocity_moves = False
    """``MC_MoveVelocity`` is refused in this mode."""
    discrete_moves = True

    def __init__(self) -> None:
        self.handshake = ProfilePositionHandshake()

    @property
    def idle(self) -> bool:
        return self.handshake.phase is PpPhase.IDLE

    def follow(self, position: float, velocity: float) -> Kinematics:
        """The set-point while the drive moves: where it is, at rest."""
        return Kinematics(position, 0.0, 0.0)

    def start(self, target_counts: int, profile: PpProfile) -> None:
        """A discrete move to ``target_counts`` with ``profile``."""
        self.handshake.start(target_counts, profile)

    def stop(self, deceleration_counts_s2: int) -> None:
        """Halt at ``deceleration_counts_s2``."""
        self.handshake.halt(deceleration_counts_s2)

    def stand(self, position_counts: int) -> None:
        """No command: the target is where the drive stands."""
        self.handshake.stand(position_counts)

    def step(self, d: DriveVariables, position_counts: int, at_rest: bool) -> ModeEvent:
        """One cycle of the handshake on the latched statusword."""
        return _PP_EVENTS[self.handshake.step(int(d.statusword.value or 0),
                                              bool(d.profile_ready.value),
                                              position_counts, at_rest)]

    def write(self, d: DriveVariables, power_requested: bool) -> None:
        """The target, controlword bits and profile for the driver."""
        pp = self.handshake
        d.target_position.value = pp.target_counts
        d.control_bits.value = pp.bits
        d.profile_velocity.value = pp.profile.velocity
        d.profile_acceleration.value = pp.profile.acceleration
        d.profile_deceleration.value = pp.profile.deceleration


class ProfileVelocityMode:
    """``mode: pv``: velocity moves and stops by the drive's ramps.

    Parameters
    ----------
    acceleration_counts_s2, deceleration_counts_s2
        The ramps of the first command (the axis's, in counts).
    """

    velocity_moves = True
    discrete_moves = False
    """``MC_MoveAbsolute``/``Relative``/``Additive`` are refused in this mode."""

    def __init__(self, acceleration_counts_s2: int, deceleration_counts_s2: int) -> None:
        self.commands = ProfileVelocityCommands(
            PvCommand(0, acceleration_counts_s2, deceleration_counts_s2))

    @property
    def idle(self) -> bool:
        return self.commands.phase is PvPhase.IDLE

    def follow(self, position: float, velocity: float) -> Kinematics:
        """The set-point while the drive moves: where it is, at its velocity."""
        return Kinematics(position, velocity, 0.0)

    def start(self, command: PvCommand) -> None:
        """Ramp to ``command``'s velocity."""
        self.commands.start(command)

    def stop(self, deceleration_counts_s2: int) -> None:
        """Velocity 0 at ``deceleration_counts_s2``."""
        self.commands.start(PvCommand(0, self.commands.command.acceleration or 1,
                                      deceleration_counts_s2))

    def stand(self, position_counts: int) -> None:
        """No command: target velocity 0."""
        self.commands.stand()

    def step(self, d: DriveVariables, position_counts: int, at_rest: bool) -> ModeEvent:
        """One cycle of the command on the latched statusword."""
        return _PV_EVENTS[self.commands.step(int(d.statusword.value or 0),
                                             bool(d.profile_ready.value))]

    def write(self, d: DriveVariables, power_requested: bool) -> None:
        """The target velocity and ramps for the driver (the target position is where
        the drive stands)."""
        c = self.commands.command
        d.target_position.value = int(d.position_actual.value)
        d.control_bits.value = 0
        d.target_velocity.value = c.velocity if power_requested else 0
        d.profile_acceleration.value = c.acceleration
        d.profile_deceleration.value = c.deceleration
