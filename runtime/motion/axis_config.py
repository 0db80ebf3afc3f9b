"""The settings of one PLCopen axis: scaling, limits, supervision, mode and homing."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from runtime.drivers.cia402.homing import HomingSetup
from runtime.motion.scurve import MoveLimits


class OperatingMode(Enum):
    """How the axis moves its drive (value: the YAML ``mode``)."""

    CSP = "csp"
    """Cyclic synchronous position: the axis sends a set-point every cycle."""
    PP = "pp"
    """Profile position: the drive's profile generator runs each move, handed over as
    one set-point (:mod:`runtime.motion.profile_mode`)."""
    PV = "pv"
    """Profile velocity: the drive ramps to the commanded velocity; velocity moves,
    halt and stop only (:mod:`runtime.motion.velocity_mode`)."""


class HomingMethod(Enum):
    """How ``MC_Home`` finds the reference (value: the YAML ``homing.method``)."""

    SET_POSITION = "set_position"
    """The axis stands where ``MC_Home.Position`` is (an absolute encoder, a jig)."""
    DRIVE = "drive"
    """The drive's own homing (CiA 402 homing mode 6, :class:`DriveHoming`); the
    home then reads ``MC_Home.Position``."""


@dataclass(frozen=True)
class DriveHoming:
    """The drive's homing procedure, in axis units (the YAML ``homing:``).

    Attributes
    ----------
    drive_method
        0x6098 homing method of the drive (e.g. 19/20: home switch, 37: present
        position); directions are the drive's.
    switch_speed, zero_speed
        0x6099.1 / 0x6099.2: speed searching for the switch and for the edge, units/s.
    acceleration
        0x609A homing acceleration, units/s^2.
    offset
        0x607C home offset: the drive's position at the home, units.
    """

    drive_method: int = 37
    switch_speed: float = 10.0
    zero_speed: float = 1.0
    acceleration: float = 100.0
    offset: float = 0.0

    def setup(self, counts_per_unit: float) -> HomingSetup:
        """The drive's homing objects in its counts."""
        scale = abs(counts_per_unit)
        return HomingSetup(self.drive_method, round(self.switch_speed * scale),
                           round(self.zero_speed * scale), round(self.acceleration * scale),
                           round(self.offset * counts_per_unit))


@dataclass(frozen=True)
class AxisConfig:
    """Settings of one axis.

    Attributes
    ----------
    counts_per_unit
        Drive position counts per axis unit (e.g. encoder counts x gear / drum
        circumference for mm of cable); negative reverses the direction.
    unit
        Name of the axis unit (documentation, HMI).
    velocity, acceleration, deceleration, jerk
        Axis limits in units/s, units/s^2, units/s^3: a command asking for more is
        limited to them.
    position_min, position_max
        Software position limits, units (infinite: none).
    following_error_window
        Largest |set-point - actual position| (units) before ErrorStop; 0 disables
        the axis's own check (the drive's still acts).
    feedback_delay_cycles
        Cycles between a set-point and the actual position that answers it (1 for a
        CSP drive that follows within a SYNC period and answers after the next SYNC).
    power_timeout_s
        How long ``MC_Power`` waits for Operation enabled before its Error.
    reset_timeout_s
        How long ``MC_Reset`` waits for the drive to leave Fault before its Error.
    mode
        Operating mode.
    homing
        Homing method.
    drive_homing
        The drive's procedure (``homing`` DRIVE).
    """

    counts_per_unit: float
    velocity: float
    acceleration: float
    deceleration: float
    jerk: float
    unit: str = "unit"
    position_min: float = -math.inf
    position_max: float = math.inf
    following_error_window: float = 0.0
    feedback_delay_cycles: int = 1
    power_timeout_s: float = 2.0
    reset_timeout_s: float = 1.0
    mode: OperatingMode = OperatingMode.CSP
    homing: HomingMethod = HomingMethod.SET_POSITION
    drive_homing: DriveHoming = DriveHoming()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.counts_per_unit) and self.counts_per_unit != 0.0):
            raise ValueError(f"counts_per_unit: expected a finite number other than 0, "
                             f"found {self.counts_per_unit}")
        self.limits()  # checks the four limits
        if not self.position_min < self.position_max:
            raise ValueError(f"position_min ({self.position_min}) must be below "
                             f"position_max ({self.position_max})")
        if self.feedback_delay_cycles < 1:
            raise ValueError(f"feedback_delay_cycles: expected >= 1, "
                             f"found {self.feedback_delay_cycles}")

    def limits(self) -> MoveLimits:
        """The axis limits as move limits."""
        return MoveLimits(self.velocity, self.acceleration, self.deceleration, self.jerk)
