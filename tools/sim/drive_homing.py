"""Homing mode (CiA 402 mode of operation 6) of a simulated drive, free of any bus.

Written from the homing mode of CiA 402 (IEC 61800-7-201): the master writes the
homing method 0x6098, the speeds 0x6099.1 (search for the switch) and 0x6099.2
(search for zero), the homing acceleration 0x609A and the home offset 0x607C, selects
mode 6 and starts the procedure with a rising edge of controlword bit 4 ("homing
operation start"); bit 4 back to 0 interrupts it. The statusword reports it in bits
10 (target reached), 12 (homing attained) and 13 (homing error):

======  ======  ======  =============================================
bit 13  bit 12  bit 10  meaning
======  ======  ======  =============================================
0       0       0       homing in progress
0       0       1       homing interrupted or not started
0       1       0       homing attained, the drive still moving
0       1       1       homing completed
1       0       0       homing error, the drive still moving
1       0       1       homing error, the drive at rest
======  ======  ======  =============================================

Methods simulated (the simulated winch has one home switch, active on the positive
side of its edge, and no index pulse):

- 19: home on the switch edge crossed in the negative direction. With the switch
  inactive the drive first runs positive at the switch speed until it is active, then
  back at the zero speed; with it active it runs negative at the zero speed at once.
- 20: home on the edge crossed in the positive direction, the mirror image of 19.
- 37 (and the older 35): home on the present position, nothing moves.

Any other method, or 19/20 on a drive without a home switch, is a homing error. At
the home the position actual value becomes the home offset (the drive's coordinates
shift; the motor does not jump), then the drive decelerates to rest at the homing
acceleration and stays where it stopped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

HOMING_MODE = 6
"""0x6060 value of homing mode."""


class HomingPhase(Enum):
    """Where a homing procedure is."""

    IDLE = "idle"
    """Not started (or interrupted and at rest)."""
    SEARCH_SWITCH = "search_switch"
    """Running at the switch speed towards the side where the switch changes state."""
    SEEK_EDGE = "seek_edge"
    """Running at the zero speed in the homing direction until the edge is crossed."""
    STOPPING = "stopping"
    """Home found: decelerating to rest at the homing acceleration."""
    INTERRUPTED = "interrupted"
    """Bit 4 fell: decelerating to rest, then IDLE."""
    ATTAINED = "attained"
    """Home found, at rest."""
    ERROR = "error"
    """Homing error: decelerating to rest, then at rest."""


@dataclass
class HomingParameters:
    """The homing objects, in drive units.

    Attributes
    ----------
    method
        0x6098 homing method.
    switch_speed_counts_s
        0x6099.1 speed during the search for the switch (counts/s, > 0).
    zero_speed_counts_s
        0x6099.2 speed during the search for zero, i.e. the edge (counts/s, > 0).
    acceleration_counts_s2
        0x609A homing acceleration (counts/s^2, > 0).
    home_offset_counts
        0x607C: the position actual value at the home.
    """

    method: int = 37
    switch_speed_counts_s: float = 50_000.0
    zero_speed_counts_s: float = 5_000.0
    acceleration_counts_s2: float = 500_000.0
    home_offset_counts: int = 0


@dataclass
class HomeSwitch:
    """The simulated winch's home switch.

    Attributes
    ----------
    edge_counts
        Where the switch changes state, in the drive's position counts (moves with
        the drive's coordinates when homing shifts them).
    """

    edge_counts: float

    def active(self, position_counts: float) -> bool:
        """The switch is pressed at ``position_counts`` (on the positive side)."""
        return position_counts >= self.edge_counts


_METHOD_DIRECTION = {19: -1.0, 20: 1.0}
"""Direction (sign of the velocity) in which each switch method crosses its home edge."""
_CURRENT_POSITION_METHODS = (35, 37)


class HomingProcedure:
    """One drive's homing: :meth:`start`, :meth:`interrupt`, :meth:`advance` each period.

    Parameters
    ----------
    parameters
        The homing objects (read at each start).
    switch
        The home switch, or None when none is wired.
    """

    def __init__(self, parameters: HomingParameters, switch: HomeSwitch | None) -> None:
        self.parameters = parameters
        self.switch = switch
        self.phase = HomingPhase.IDLE
        self._direction = 1.0
        self._speed = 0.0

    @property
    def attained(self) -> bool:
        """Statusword bit 12: the home was found (at rest or still stopping)."""
        return self.phase in (HomingPhase.STOPPING, HomingPhase.ATTAINED)

    @property
    def error(self) -> bool:
        """Statusword bit 13."""
        return self.phase is HomingPhase.ERROR

    @property
    def running(self) -> bool:
        """The procedure commands motion (not IDLE, ATTAINED or ERROR at rest)."""
        return self.phase in (HomingPhase.SEARCH_SWITCH, HomingPhase.SEEK_EDGE,
                              HomingPhase.STOPPING, HomingPhase.INTERRUPTED)

    def start(self, position_counts: float) -> float | None:
        """Rising edge of controlword bit 4 at ``position_counts``.

        Returns
        -------
        float or None
            The shift of the drive's coordinates (counts) when the method homes on the
            present position, else None.
        """
        p = self.parameters
        if p.method in _CURRENT_POSITION_METHODS:
            self.phase = HomingPhase.ATTAINED
            return p.home_offset_counts - position_counts
        direction = _METHOD_DIRECTION.get(p.method)
        speeds_ok = all(math.isfinite(v) and v > 0.0 for v in (
            p.switch_speed_counts_s, p.zero_speed_counts_s, p.acceleration_counts_s2))
        if direction is None or self.switch is None or not speeds_ok:
            self.phase = HomingPhase.ERROR
            return None
        # Moving in the homing direction crosses the edge only from the side where the
        # switch is active for method 19 (inactive for 20); else first go there.
        active = self.switch.active(position_counts)
        on_far_side = active if direction < 0.0 else not active
        if on_far_side:
            self._seek(direction)
        else:
            self.phase = HomingPhase.SEARCH_SWITCH
            self._direction = -direction
            self._speed = p.switch_speed_counts_s
        return None

    def interrupt(self) -> None:
        """Controlword bit 4 fell: stop, homing not attained."""
        if self.phase in (HomingPhase.SEARCH_SWITCH, HomingPhase.SEEK_EDGE):
            self.phase = HomingPhase.INTERRUPTED
        elif self.phase is HomingPhase.ATTAINED or self.phase is HomingPhase.ERROR:
            self.phase = HomingPhase.IDLE

    def _seek(self, direction: float) -> None:
        self.phase = HomingPhase.SEEK_EDGE
        self._direction = direction
        self._speed = self.parameters.zero_speed_counts_s

    def commanded_velocity(self) -> float:
        """The velocity the procedure asks for now (counts/s; 0 when stopping)."""
        if self.phase in (HomingPhase.SEARCH_SWITCH, HomingPhase.SEEK_EDGE):
            return self._direction * self._speed
        return 0.0

    def advance(self, before_counts: float, after_counts: float,
                velocity_counts_s: float) -> float | None:
        """After one period of motion from ``before_counts`` to ``after_counts``.

        Returns
        -------
        float or None
            The shift of the drive's coordinates (counts) when the home edge was
            crossed in this period (the edge becomes the home offset), else None.
        """
        switch = self.switch
        phase = self.phase
        at_rest = velocity_counts_s == 0.0
        if phase in (HomingPhase.STOPPING, HomingPhase.INTERRUPTED) and at_rest:
            self.phase = (HomingPhase.ATTAINED if phase is HomingPhase.STOPPING
                          else HomingPhase.IDLE)
            return None
        if switch is None or phase not in (HomingPhase.SEARCH_SWITCH, HomingPhase.SEEK_EDGE):
            return None
        was, now = switch.active(before_counts), switch.active(after_counts)
        if phase is HomingPhase.SEARCH_SWITCH:
            if was != now:
                # Past the edge: come back through it at the zero speed.
                self._seek(-self._direction)
            return None
        crossed = was != now and math.copysign(1.0, after_counts - before_counts) \
            == self._direction
        if not crossed:
            return None
        self.phase = HomingPhase.STOPPING
        return self.parameters.home_offset_counts - switch.edge_counts

    def statusword_bits(self, velocity_counts_s: float) -> int:
        """Bits 10, 12 and 13 of the statusword in homing mode."""
        at_rest = velocity_counts_s == 0.0
        phase = self.phase
        if phase is HomingPhase.ATTAINED:
            return (1 << 12) | (1 << 10)
        if phase is HomingPhase.STOPPING:
            return 1 << 12
        if phase is HomingPhase.ERROR:
            return (1 << 13) | ((1 << 10) if at_rest else 0)
        if phase is HomingPhase.IDLE or (phase is HomingPhase.INTERRUPTED and at_rest):
            return 1 << 10
        return 0
