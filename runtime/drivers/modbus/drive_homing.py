"""A Modbus drive's own homing: the :class:`HomingSequencer` on the cyclic exchange.

On Modbus every cycle's exchange writes the controlword and the target; a drive that
homes by itself also gets, in that same write, its mode of operation 0x6060 (the
cyclic mode, or 6 while the sequencer asks for homing) and the homing objects 0x6098,
0x6099.1/.2, 0x609A and 0x607C, wherever its register map places them. The mode the
drive shows is read back in 0x6061 with the statusword. Nothing runs off the cycle.
"""

from __future__ import annotations

from runtime.drivers.cia402.homing import HomingSequencer, HomingSetup, HomingStatus
from runtime.drivers.modbus.drive_register_map import DriveObject

MODE_SWITCH_CYCLES = 50
"""Cycles a mode change may take (0x6061 showing the mode written) before it counts as
refused: the homing then ends in error."""

HOMING_OBJECTS = (
    DriveObject.MODES_OF_OPERATION,
    DriveObject.HOMING_METHOD,
    DriveObject.HOMING_SPEED_SWITCH,
    DriveObject.HOMING_SPEED_ZERO,
    DriveObject.HOMING_ACCELERATION,
    DriveObject.HOME_OFFSET,
)
"""What the cyclic write carries besides the controlword and the target."""


class ModbusDriveHoming:
    """One drive's homing on Modbus.

    Parameters
    ----------
    setup
        The homing parameters.
    cyclic_mode
        The mode the device runs (0x6060 value) and returns to.
    """

    def __init__(self, setup: HomingSetup, cyclic_mode: int) -> None:
        self.sequencer = HomingSequencer(setup, cyclic_mode)
        self.mode = cyclic_mode
        """The mode of operation written in every exchange."""
        self._switch_cycles = 0

    @property
    def status(self) -> HomingStatus:
        """The ``homing_status`` to publish."""
        return self.sequencer.status

    @property
    def active(self) -> bool:
        """A procedure is under way: statusword bit 13 is the homing error."""
        return self.sequencer.status in (HomingStatus.SWITCHING_MODE,
                                         HomingStatus.IN_PROGRESS)

    def values(self) -> dict[DriveObject, int]:
        """The objects of :data:`HOMING_OBJECTS` for this cycle's write."""
        s = self.sequencer.setup
        return {DriveObject.MODES_OF_OPERATION: self.mode,
                DriveObject.HOMING_METHOD: s.method,
                DriveObject.HOMING_SPEED_SWITCH: s.switch_speed_counts_s,
                DriveObject.HOMING_SPEED_ZERO: s.zero_speed_counts_s,
                DriveObject.HOMING_ACCELERATION: s.acceleration_counts_s2,
                DriveObject.HOME_OFFSET: s.home_offset_counts}

    def step(self, request: bool, statusword: int | None, operation_enabled: bool,
             mode_shown: int | None) -> int:
        """One cycle; returns the controlword bits to add to Enable operation."""
        switching = self.mode != mode_shown
        self._switch_cycles = self._switch_cycles + 1 if switching else 0
        failed = self._switch_cycles > MODE_SWITCH_CYCLES
        step = self.sequencer.step(request, statusword, operation_enabled,
                                   None if switching and not failed else mode_shown, failed)
        if step.mode is not None:
            self.mode = step.mode
            self._switch_cycles = 0
        return step.control_bits
