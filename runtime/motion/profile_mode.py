"""A PLCopen axis in profile position (``mode: pp``): the drive plans the moves.

Written from the profile position mode of CiA 402 (IEC 61800-7-201). The axis hands
each move to the drive as one set-point:

1. the profile (0x6081 velocity, 0x6083 acceleration, 0x6084 deceleration, counts) in
   the drive's ``profile_*`` variables, and a wait for ``profile_ready`` (the driver
   wrote them) with the drive's set-point buffer free (statusword bit 12 clear);
2. the target 0x607A with controlword bit 4 (new set-point) and bit 5 (change set
   immediately: a newer move aborts the running one, PLCopen's mcAborting), held until
   the drive acknowledges it in statusword bit 12;
3. bit 4 cleared; the move is done when the drive reports target reached (bit 10)
   standing on the target count, with bit 12 clear again.

``MC_Halt`` and ``MC_Stop`` write their deceleration into 0x6084, then set bit 8
(halt); at rest (bit 10) the axis hands over a set-point on the present position
before releasing bit 8, so that the drive does not resume the old target, and the
command is done when that one is reached. There is no set-point per cycle, so the
axis's own following-error window does not apply (the drive's, statusword bit 13,
does) and velocity moves need profile velocity mode (refused here).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

NEW_SET_POINT = 1 << 4
CHANGE_IMMEDIATELY = 1 << 5
HALT = 1 << 8
TARGET_REACHED = 1 << 10
SET_POINT_ACKNOWLEDGE = 1 << 12
HANDSHAKE_TIMEOUT_CYCLES = 50
"""Cycles the profile write or the acknowledge may take before the set-point counts as
refused (the axis then goes to ErrorStop)."""


class PpPhase(Enum):
    """Where the handshake of one set-point is."""

    IDLE = "idle"
    WAIT_PROFILE = "wait_profile"
    """The profile is being written, or the drive's buffer is still full."""
    WAIT_ACK = "wait_ack"
    """Bit 4 set: waiting for statusword bit 12."""
    RUNNING = "running"
    """Acknowledged, bit 4 cleared: waiting for target reached."""
    HALTING = "halting"
    """Waiting for the halt's deceleration in 0x6084, then bit 8 set: waiting for the
    drive at rest."""
    HALT_REPLACE = "halt_replace"
    """At rest under halt: a set-point on the present position (bit 4, bit 8 still
    set), so that releasing the halt does not resume the old target."""


class PpEvent(Enum):
    """What one step of the handshake found."""

    NONE = "none"
    REACHED = "reached"
    """At the target (a move) or at rest (a halt)."""
    TIMEOUT = "timeout"
    """The profile was not written or the set-point not acknowledged in time."""


@dataclass(frozen=True)
class PpProfile:
    """One set-point's profile, drive counts (all > 0)."""

    velocity: int
    acceleration: int
    deceleration: int


class ProfilePositionHandshake:
    """The set-point handshake of one axis (see the module docstring)."""

    def __init__(self) -> None:
        self.phase = PpPhase.IDLE
        self.target_counts = 0
        self.profile = PpProfile(0, 0, 0)
        self.bits = 0
        """Controlword bits 4, 5, 8 to send this cycle."""
        self._cycles = 0

    def start(self, target_counts: int, profile: PpProfile) -> None:
        """A new move: to ``target_counts`` with ``profile`` (aborts a running one)."""
        self.target_counts = target_counts
        self.profile = profile
        self.phase = PpPhase.WAIT_PROFILE
        self.bits = CHANGE_IMMEDIATELY
        self._cycles = 0

    def halt(self, deceleration_counts_s2: int) -> None:
        """Stop at ``deceleration_counts_s2`` (0x6084) and stand."""
        p = self.profile
        self.profile = PpProfile(max(p.velocity, 1), max(p.acceleration, 1),
                                 deceleration_counts_s2)
        self.phase = PpPhase.HALTING
        self.bits = CHANGE_IMMEDIATELY
        self._cycles = 0

    def stand(self, position_counts: int) -> None:
        """No command: the target stays on the drive's position, no bits."""
        self.phase = PpPhase.IDLE
        self.target_counts = position_counts
        self.bits = 0

    def step(self, statusword: int, profile_ready: bool, position_counts: int,
             at_rest: bool) -> PpEvent:
        """One cycle with the latched statusword, ``profile_ready`` and position."""
        phase = self.phase
        self._cycles += 1
        if phase is PpPhase.WAIT_PROFILE:
            if profile_ready and not statusword & SET_POINT_ACKNOWLEDGE:
                self.phase, self._cycles = PpPhase.WAIT_ACK, 0
                self.bits = NEW_SET_POINT | CHANGE_IMMEDIATELY
        elif phase is PpPhase.WAIT_ACK:
            if statusword & SET_POINT_ACKNOWLEDGE:
                self.phase, self._cycles = PpPhase.RUNNING, 0
                self.bits = CHANGE_IMMEDIATELY
        elif phase is PpPhase.RUNNING:
            if statusword & TARGET_REACHED and not statusword & SET_POINT_ACKNOWLEDGE \
                    and position_counts == self.target_counts:
                self.stand(position_counts)
                return PpEvent.REACHED
            return PpEvent.NONE
        elif phase is PpPhase.HALTING:
            if profile_ready:
                self.bits = CHANGE_IMMEDIATELY | HALT
                self._cycles = 0
            if self.bits & HALT and statusword & TARGET_REACHED and at_rest \
                    and not statusword & SET_POINT_ACKNOWLEDGE:
                self.target_counts = position_counts
                self.phase, self._cycles = PpPhase.HALT_REPLACE, 0
                self.bits = NEW_SET_POINT | CHANGE_IMMEDIATELY | HALT
            elif self.bits & HALT:
                return PpEvent.NONE
        elif phase is PpPhase.HALT_REPLACE:
            if statusword & SET_POINT_ACKNOWLEDGE:
                self.phase, self._cycles = PpPhase.RUNNING, 0
                self.bits = CHANGE_IMMEDIATELY
        else:
            return PpEvent.NONE
        if self._cycles > HANDSHAKE_TIMEOUT_CYCLES:
            self.stand(position_counts)
            return PpEvent.TIMEOUT
        return PpEvent.NONE
