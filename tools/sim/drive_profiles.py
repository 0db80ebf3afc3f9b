"""Profile position (CiA 402 mode 1) and profile velocity (mode 3) of a simulated drive.

Written from the profile position and profile velocity modes of CiA 402
(IEC 61800-7-201); free of any bus, advanced one period at a time by
:class:`~tools.sim.drive_model.Cia402DriveModel`.

**Profile position.** The master writes the target 0x607A, the profile velocity
0x6081 (limited by the max profile velocity 0x607F), the profile acceleration 0x6083
and deceleration 0x6084, and hands the set-point over with the handshake of the
controlword and the statusword:

- controlword bit 4 (new set-point) rising: the drive takes the target and sets
  statusword bit 12 (set-point acknowledge); bit 4 falling clears bit 12 again;
- controlword bit 5 (change set immediately) 1: the new set-point replaces the
  running one at once; 0: it waits (one set-point buffered) until the running one
  is reached, bit 12 staying set until it is taken;
- controlword bit 6: 0 absolute target, 1 relative to the last target;
- controlword bit 8 (halt): decelerate at 0x6084 and stand; released, the drive goes
  on to its target;
- statusword bit 10 (target reached): at the target at rest, or at rest under halt.

The profile is trapezoidal (0x6086 = 0, linear ramps): accelerate at 0x6083 to the
profile velocity, decelerate at 0x6084 so as to stop on the target; the period that
reaches the target count ends there at rest.

**Profile velocity.** The target velocity 0x60FF (counts/s, limited by 0x607F) is
reached with ramps at 0x6083 (speeding up) and 0x6084 (slowing down); statusword bit
10 (target reached) is set at the target velocity, bit 12 (speed) when the velocity is
0; halt (bit 8) ramps to 0 at 0x6084.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PP_MODE = 1
PV_MODE = 3
NEW_SET_POINT_BIT = 1 << 4
CHANGE_IMMEDIATELY_BIT = 1 << 5
RELATIVE_BIT = 1 << 6
HALT_BIT = 1 << 8
TARGET_REACHED_BIT = 1 << 10
SET_POINT_ACK_BIT = 1 << 12
"""Profile position: set-point acknowledge. Profile velocity: speed is 0."""


@dataclass
class ProfileParameters:
    """The profile objects, drive units.

    Attributes
    ----------
    profile_velocity_counts_s
        0x6081 (profile position), counts/s.
    max_profile_velocity_counts_s
        0x607F: limits 0x6081 and 0x60FF, counts/s.
    acceleration_counts_s2, deceleration_counts_s2
        0x6083 and 0x6084, counts/s^2 (> 0).
    """

    profile_velocity_counts_s: float = 500_000.0
    max_profile_velocity_counts_s: float = 1_000_000.0
    acceleration_counts_s2: float = 5_000_000.0
    deceleration_counts_s2: float = 5_000_000.0

    def velocity_limit(self, asked: float) -> float:
        """``asked`` (counts/s, >= 0) limited by 0x607F."""
        return min(abs(asked), self.max_profile_velocity_counts_s)


@dataclass
class Motion:
    """Position and velocity of the motor, counts and counts/s."""

    position: float
    velocity: float


def _ramp(v: float, v_cmd: float, p: ProfileParameters, dt_s: float) -> float:
    """The velocity after one period towards ``v_cmd``: 0x6083 when speeding up, 0x6084
    when slowing down (or reversing)."""
    speeding_up = abs(v_cmd) > abs(v) and (v == 0.0 or math.copysign(1.0, v_cmd)
                                           == math.copysign(1.0, v))
    step = (p.acceleration_counts_s2 if speeding_up else p.deceleration_counts_s2) * dt_s
    return v + min(max(v_cmd - v, -step), step)


class ProfilePosition:
    """Profile position mode of one drive (see the module docstring)."""

    def __init__(self, parameters: ProfileParameters) -> None:
        self.parameters = parameters
        self.target: float | None = None
        """The set-point being run to, counts (None: none yet)."""
        self.pending: float | None = None
        """A set-point waiting for the running one to end (bit 5 was 0)."""
        self.acknowledged = False
        """Statusword bit 12."""
        self.halted = False
        self._previous_word = 0

    def controlword(self, word: int, new_target_counts: int, position: float,
                    velocity: float) -> None:
        """A controlword written (with the target 0x607A of the same write), the motor
        at ``position`` (counts) and ``velocity`` (counts/s)."""
        previous, self._previous_word = self._previous_word, word
        self.halted = bool(word & HALT_BIT)
        rising = word & NEW_SET_POINT_BIT and not previous & NEW_SET_POINT_BIT
        if rising and not (self.acknowledged and self.pending is not None):
            base = self.pending if self.pending is not None else (
                self.target if self.target is not None else position)
            target = base + new_target_counts if word & RELATIVE_BIT else \
                float(new_target_counts)
            if word & CHANGE_IMMEDIATELY_BIT or self.target is None or \
                    self._at(position, velocity):
                self.target, self.pending = target, None
            else:
                self.pending = target
            self.acknowledged = True
        elif not word & NEW_SET_POINT_BIT and self.pending is None:
            self.acknowledged = False

    def reset(self, position: float) -> None:
        """Entering the mode or Operation enabled: stand where the motor is."""
        self.target, self.pending = position, None
        self.acknowledged = False
        self.halted = False

    def _at(self, position: float, velocity: float) -> bool:
        return self.target is not None and round(position) == round(self.target) \
            and velocity == 0.0

    def advance(self, m: Motion, dt_s: float) -> None:
        """One period: ramp along the trapezoid, land on the target count."""
        p = self.parameters
        if self.target is None:
            self.target = m.position
        if self.halted:
            v_new = _ramp(m.velocity, 0.0, p, dt_s)
            m.position += 0.5 * (m.velocity + v_new) * dt_s
            m.velocity = v_new
            return
        error = self.target - m.position
        if error == 0.0 and m.velocity == 0.0:
            self._take_pending()
            return
        v_max = p.velocity_limit(p.profile_velocity_counts_s)
        # The fastest velocity at the end of this period from which ramps at 0x6084
        # (sampled as this loop integrates them) still stop on the target: covering
        # (v + v_new) / 2 * dt now and v_new^2 / (2 d) after.
        d = p.deceleration_counts_s2
        toward = m.velocity * math.copysign(1.0, error)  # > 0: approaching
        room = abs(error) - 0.5 * toward * dt_s
        half = 0.5 * d * dt_s
        v_stop = -half + math.sqrt(half * half + 2.0 * d * room) if room > 0.0 else 0.0
        v_cmd = math.copysign(min(v_max, v_stop), error)
        v_new = _ramp(m.velocity, v_cmd, p, dt_s)
        new_position = m.position + 0.5 * (m.velocity + v_new) * dt_s
        crossed = (self.target - new_position) * error <= 0.0
        if crossed or (abs(self.target - new_position) < 0.5
                       and abs(v_new) <= p.deceleration_counts_s2 * dt_s):
            m.position, m.velocity = self.target, 0.0  # on the target count, at rest
            self._take_pending()
            return
        m.position, m.velocity = new_position, v_new

    def _take_pending(self) -> None:
        if self.pending is not None:
            self.target, self.pending = self.pending, None
            if not self._previous_word & NEW_SET_POINT_BIT:
                self.acknowledged = False

    def statusword_bits(self, m: Motion) -> int:
        """Bits 10 (target reached) and 12 (set-point acknowledge)."""
        word = SET_POINT_ACK_BIT if self.acknowledged else 0
        at_rest = m.velocity == 0.0
        if at_rest and (self.halted or (self.pending is None and (
                self.target is None or round(m.position) == round(self.target)))):
            word |= TARGET_REACHED_BIT
        return word


class ProfileVelocity:
    """Profile velocity mode of one drive (see the module docstring)."""

    def __init__(self, parameters: ProfileParameters) -> None:
        self.parameters = parameters
        self.target_velocity = 0.0
        """0x60FF, counts/s."""
        self.halted = False

    def controlword(self, word: int) -> None:
        """A controlword written."""
        self.halted = bool(word & HALT_BIT)

    def advance(self, m: Motion, dt_s: float) -> None:
        """One period: ramp towards the target velocity (0 under halt)."""
        p = self.parameters
        asked = 0.0 if self.halted else math.copysign(
            p.velocity_limit(self.target_velocity), self.target_velocity)
        v_new = _ramp(m.velocity, asked, p, dt_s)
        m.position += 0.5 * (m.velocity + v_new) * dt_s
        m.velocity = v_new

    def statusword_bits(self, m: Motion) -> int:
        """Bits 10 (target velocity reached, or at rest under halt) and 12 (speed 0)."""
        p = self.parameters
        asked = 0.0 if self.halted else math.copysign(
            p.velocity_limit(self.target_velocity), self.target_velocity)
        word = TARGET_REACHED_BIT if m.velocity == asked else 0
        if m.velocity == 0.0:
            word |= SET_POINT_ACK_BIT
        return word
