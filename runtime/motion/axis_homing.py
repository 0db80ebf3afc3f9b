"""An axis's homing: ``MC_Home`` by set position, or by the drive's own procedure.

With set-position homing the axis stands at the commanded position after the next
cycle. With the drive's homing (CiA 402 mode 6, ``homing: drive``) the driver runs the
drive's procedure while ``homing_start`` is TRUE and reports it in ``homing_status``;
the axis stays in Homing until the drive attained its home, whose position (the home
offset, in counts) then reads the commanded position.
"""

from __future__ import annotations

from enum import Enum

from runtime.drivers.cia402.homing import HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.motion.axis_config import AxisConfig, HomingMethod
from runtime.motion.axis_feedback import AxisFeedback
from runtime.motion.state_diagram import AxisState


class HomingOutcome(Enum):
    """What a cycle of the drive's homing found."""

    UNDER_WAY = "under_way"
    ATTAINED = "attained"
    FAILED = "failed"


class AxisHoming:
    """The homing request of one axis and, with the drive's homing, its progress.

    Parameters
    ----------
    config
        The axis's settings (``homing``, ``drive_homing``).
    drive
        The drive's role variables (``homing_status`` is read).
    """

    def __init__(self, config: AxisConfig, drive: DriveVariables) -> None:
        self.config = config
        self.drive = drive
        self.by_drive = config.homing is HomingMethod.DRIVE
        """The drive homes itself (mode 6)."""
        self.position: float | None = None
        """The position the home reads (units); None: no homing requested."""
        self._seen = False

    def start(self, position: float) -> None:
        """``MC_Home``: the home will read ``position`` (units)."""
        self.position = position
        self._seen = False

    @property
    def status(self) -> HomingStatus:
        """Where the drive's own homing is (IDLE without drive homing)."""
        if not self.by_drive:
            return HomingStatus.IDLE
        try:
            return HomingStatus(int(self.drive.homing_status.value or 0))
        except ValueError:
            return HomingStatus.ERROR

    def plausible_speed(self, state: AxisState, dt_s: float) -> float | None:
        """While the drive homes, the fastest it may move (units/s); None otherwise."""
        if not (self.by_drive and state is AxisState.HOMING):
            return None
        h = self.config.drive_homing
        return max(h.switch_speed, h.zero_speed) + h.acceleration * dt_s

    def drive_moves_itself(self, state: AxisState) -> bool:
        """In Homing by the drive, or after it while the drive is still in homing mode
        (an interrupted procedure going back to the cyclic mode)."""
        if not self.by_drive:
            return False
        return state is AxisState.HOMING or self.status in (
            HomingStatus.SWITCHING_MODE, HomingStatus.IN_PROGRESS)

    def advance(self) -> HomingOutcome:
        """One cycle in Homing by the drive."""
        status = self.status
        if status in (HomingStatus.SWITCHING_MODE, HomingStatus.IN_PROGRESS):
            self._seen = True
            return HomingOutcome.UNDER_WAY
        if not self._seen:
            return HomingOutcome.UNDER_WAY  # the request has not reached the driver yet
        if status is not HomingStatus.ATTAINED:
            return HomingOutcome.FAILED
        return HomingOutcome.ATTAINED

    def home_counts(self) -> int:
        """The drive's position actual value at its home (the home offset, counts)."""
        return self.config.drive_homing.setup(self.config.counts_per_unit).home_offset_counts

    def home(self, feedback: AxisFeedback) -> None:
        """The drive attained its home: its home (position actual = the home offset)
        reads the commanded position (0 when none was given)."""
        position = self.position if self.position is not None else 0.0
        feedback.home_at(self.home_counts(), position, int(self.drive.position_actual.value))
