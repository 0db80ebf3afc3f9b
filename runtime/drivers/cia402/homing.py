"""The master side of a CiA 402 drive's own homing (mode of operation 6), on any bus.

Written from the homing mode of CiA 402 (IEC 61800-7-201). The program (a PLCopen
axis) holds the drive's ``homing_start`` TRUE; :class:`HomingSequencer` then, one step
per cycle:

1. asks the bus layer for the homing parameters (0x6098 method, 0x6099.1/.2 speeds,
   0x609A acceleration, 0x607C home offset) and mode 6 (0x6060), and waits until the
   drive displays it (0x6061);
2. sets controlword bit 4 ("homing operation start") on the Enable operation word and
   watches statusword bits 10 (target reached), 12 (homing attained) and 13 (homing
   error): 12 and 10 together are a completed homing, 13 an error;
3. clears bit 4 and asks for the cyclic mode again, and reports the outcome in
   ``homing_status`` (:class:`HomingStatus`) until ``homing_start`` falls.

``homing_start`` falling during the procedure clears bit 4 (the drive stops: an
interrupt) and returns to the cyclic mode. The drive leaving Operation enabled ends
the procedure in error. The bus layer does the transfers (the CANopen master by SDO,
off the cycle); this module never talks to a bus.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum

from runtime.drivers.cia402.controlword import ControlBit
from runtime.drivers.cia402.objects import (
    HOMING_SPEED_SWITCH_SUB,
    HOMING_SPEED_ZERO_SUB,
    Cia402Object,
)

HOMING_MODE = 6
"""0x6060 value of homing mode."""
HOMING_START_BIT = int(ControlBit.OPERATION_MODE_SPECIFIC_4)
TARGET_REACHED_BIT = 1 << 10
HOMING_ATTAINED_BIT = 1 << 12
HOMING_ERROR_BIT = 1 << 13
NOT_STARTED_CYCLES = 5
"""Cycles after bit 4 was set that the drive may still report "not started" (bit 10
alone) before the start counts as refused: the word must reach it and its statusword
come back."""


class HomingStatus(IntEnum):
    """The ``homing_status`` role's values."""

    IDLE = 0
    SWITCHING_MODE = 1
    """Parameters and mode 6 (or the cyclic mode, after the procedure) under way."""
    IN_PROGRESS = 2
    ATTAINED = 3
    """Homing completed and the drive back in its cyclic mode."""
    ERROR = 4
    """Homing error (bit 13), refused start, lost Operation enabled, or a failed
    mode change or parameter write."""


@dataclass(frozen=True)
class HomingSetup:
    """The homing objects of one drive, in drive units.

    Attributes
    ----------
    method
        0x6098 homing method (e.g. 19/20 home switch, 37 present position).
    switch_speed_counts_s, zero_speed_counts_s
        0x6099.1 / 0x6099.2 speeds (counts/s).
    acceleration_counts_s2
        0x609A homing acceleration (counts/s^2).
    home_offset_counts
        0x607C: the position actual value at the home (counts).
    """

    method: int
    switch_speed_counts_s: int
    zero_speed_counts_s: int
    acceleration_counts_s2: int
    home_offset_counts: int

    def writes(self) -> tuple[tuple[int, int, int], ...]:
        """The (index, subindex, value) writes of the parameters, in order."""
        o = Cia402Object
        return ((o.HOMING_METHOD, 0, self.method),
                (o.HOMING_SPEEDS, HOMING_SPEED_SWITCH_SUB, self.switch_speed_counts_s),
                (o.HOMING_SPEEDS, HOMING_SPEED_ZERO_SUB, self.zero_speed_counts_s),
                (o.HOMING_ACCELERATION, 0, self.acceleration_counts_s2),
                (o.HOME_OFFSET, 0, self.home_offset_counts))


class _Phase(Enum):
    IDLE = "idle"
    TO_HOMING = "to_homing"
    RUNNING = "running"
    TO_CYCLIC = "to_cyclic"
    ENDED = "ended"


@dataclass(frozen=True)
class HomingStep:
    """What the sequencer asks of the bus layer in one cycle.

    Attributes
    ----------
    control_bits
        Bits to OR into the controlword (bit 4 while homing runs).
    mode
        The mode of operation wanted now (None: no change).
    write_parameters
        Write the homing parameters before the mode (once per procedure).
    """

    control_bits: int = 0
    mode: int | None = None
    write_parameters: bool = False


class HomingSequencer:
    """One drive's homing from the master's side (see the module docstring).

    Parameters
    ----------
    setup
        The homing parameters.
    cyclic_mode
        The mode to return to (8: cyclic synchronous position).
    """

    def __init__(self, setup: HomingSetup, cyclic_mode: int) -> None:
        self.setup = setup
        self.cyclic_mode = cyclic_mode
        self.status = HomingStatus.IDLE
        self._phase = _Phase.IDLE
        self._outcome = HomingStatus.IDLE
        self._cycles = 0

    def step(self, request: bool, statusword: int | None, operation_enabled: bool,
             mode_shown: int | None, mode_failed: bool) -> HomingStep:
        """One cycle.

        Parameters
        ----------
        request
            ``homing_start`` of this cycle.
        statusword
            The statusword latched this cycle (None: none fresh).
        operation_enabled
            The drive is in Operation enabled.
        mode_shown
            The mode the drive confirmed (0x6061) after the bus layer's last mode
            change, None while a change is under way.
        mode_failed
            The last parameter or mode transfer failed.
        """
        phase = self._phase
        if phase is _Phase.IDLE:
            if request and operation_enabled:
                self._phase = _Phase.TO_HOMING
                self.status = HomingStatus.SWITCHING_MODE
                return HomingStep(mode=HOMING_MODE, write_parameters=True)
            self.status = HomingStatus.IDLE
            return HomingStep()
        if phase is _Phase.TO_HOMING:
            if mode_failed or not operation_enabled or not request:
                return self._back(HomingStatus.ERROR if request else HomingStatus.IDLE)
            if mode_shown == HOMING_MODE:
                self._phase = _Phase.RUNNING
                self.status = HomingStatus.IN_PROGRESS
                self._cycles = 0
                return HomingStep(control_bits=HOMING_START_BIT)
            return HomingStep()
        if phase is _Phase.RUNNING:
            return self._running(request, statusword, operation_enabled)
        if phase is _Phase.TO_CYCLIC:
            if mode_shown == self.cyclic_mode or mode_failed:
                self._phase = _Phase.ENDED
                self.status = HomingStatus.ERROR if mode_failed else self._outcome
            return HomingStep()
        # ENDED: the outcome stays until the request falls.
        if not request:
            self._phase = _Phase.IDLE
            self.status = HomingStatus.IDLE
        return HomingStep()

    def _running(self, request: bool, statusword: int | None,
                 operation_enabled: bool) -> HomingStep:
        if not operation_enabled:
            return self._back(HomingStatus.ERROR)
        if not request:
            return self._back(HomingStatus.IDLE)  # bit 4 falls: the drive stops
        self._cycles += 1
        if statusword is None:
            return HomingStep(control_bits=HOMING_START_BIT)
        bits = statusword & (TARGET_REACHED_BIT | HOMING_ATTAINED_BIT | HOMING_ERROR_BIT)
        if bits == TARGET_REACHED_BIT | HOMING_ATTAINED_BIT:
            return self._back(HomingStatus.ATTAINED)
        if bits & HOMING_ERROR_BIT and bits & TARGET_REACHED_BIT:
            return self._back(HomingStatus.ERROR)  # error, the drive at rest
        if bits == TARGET_REACHED_BIT and self._cycles > NOT_STARTED_CYCLES:
            return self._back(HomingStatus.ERROR)  # never started, or interrupted
        return HomingStep(control_bits=HOMING_START_BIT)

    def _back(self, outcome: HomingStatus) -> HomingStep:
        """Bit 4 off and back to the cyclic mode; ``outcome`` once it is shown."""
        self._outcome = outcome
        self._phase = _Phase.TO_CYCLIC
        self.status = HomingStatus.SWITCHING_MODE
        return HomingStep(mode=self.cyclic_mode)
