"""A PLCopen axis in profile velocity (``mode: pv``): the drive ramps to a velocity.

Written from the profile velocity mode of CiA 402 (IEC 61800-7-201). A command writes
the drive's ramps (0x6083 acceleration, 0x6084 deceleration) and its target velocity
0x60FF (counts/s) into the drive's variables; the driver writes them (``profile_ready``
when done), and the drive reports statusword bit 10 (target reached: at the target
velocity) and bit 12 (speed 0). ``MC_MoveVelocity`` is in velocity once the values are
written and the drive reports bit 10; ``MC_Halt`` and ``MC_Stop`` ask for velocity 0 at
their deceleration and are done at rest. The statusword of the cycle a write ends in
may answer the old values, so the first :data:`SETTLE_CYCLES` after it are not read.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

TARGET_REACHED = 1 << 10
SPEED_ZERO = 1 << 12
SETTLE_CYCLES = 2
"""Cycles after ``profile_ready`` before the statusword counts for the new values."""
WRITE_TIMEOUT_CYCLES = 50
"""Cycles the driver may take to write the values before the command counts as
refused (the axis then goes to ErrorStop)."""


class PvPhase(Enum):
    """Where the command is."""

    IDLE = "idle"
    """Standing (target velocity 0) or not commanding."""
    WRITING = "writing"
    """The values are being written."""
    RAMPING = "ramping"
    """Written: the drive ramps; done at the target velocity (or at rest)."""
    AT_VELOCITY = "at_velocity"
    """A velocity move at its velocity (it goes on until another command)."""


class PvEvent(Enum):
    """What one step found."""

    NONE = "none"
    REACHED = "reached"
    """At the target velocity (a velocity move) or at rest (a stop)."""
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class PvCommand:
    """One command's values, drive counts."""

    velocity: int
    """0x60FF, counts/s (0: stop)."""
    acceleration: int
    deceleration: int


class ProfileVelocityCommands:
    """The commands of one axis in profile velocity (see the module docstring)."""

    def __init__(self, initial: PvCommand) -> None:
        self.phase = PvPhase.IDLE
        self.command = initial
        """The values asked of the drive now (at start: velocity 0, the axis's ramps)."""
        self._ready_cycles = 0
        self._cycles = 0

    def start(self, command: PvCommand) -> None:
        """A velocity move, or a stop (velocity 0); replaces the running command."""
        self.command = command
        self.phase = PvPhase.WRITING
        self._ready_cycles = 0
        self._cycles = 0

    def stand(self) -> None:
        """No command: velocity 0 at the last ramps."""
        c = self.command
        self.command = PvCommand(0, c.acceleration, c.deceleration)
        self.phase = PvPhase.IDLE

    def step(self, statusword: int, profile_ready: bool) -> PvEvent:
        """One cycle with the latched statusword and ``profile_ready``."""
        if self.phase is PvPhase.IDLE or self.phase is PvPhase.AT_VELOCITY:
            return PvEvent.NONE
        self._cycles += 1
        if self.phase is PvPhase.WRITING:
            if profile_ready:
                self.phase = PvPhase.RAMPING
            elif self._cycles > WRITE_TIMEOUT_CYCLES:
                self.stand()
                return PvEvent.TIMEOUT
            return PvEvent.NONE
        self._ready_cycles += 1
        if self._ready_cycles < SETTLE_CYCLES:
            return PvEvent.NONE
        at_rest = bool(statusword & SPEED_ZERO)
        if self.command.velocity == 0:
            if at_rest and statusword & TARGET_REACHED:
                self.phase = PvPhase.IDLE
                return PvEvent.REACHED
        elif statusword & TARGET_REACHED:
            self.phase = PvPhase.AT_VELOCITY
            return PvEvent.REACHED
        return PvEvent.NONE
