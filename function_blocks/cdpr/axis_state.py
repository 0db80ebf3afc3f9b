"""States of the CDPR motion axis."""

from __future__ import annotations

from enum import IntEnum


class AxisState(IntEnum):
    """State of :class:`function_blocks.cdpr.motion_axis.CdprMotionAxis` (INT output)."""

    DISABLED = 0
    """Drives not requested; targets follow the actual positions."""
    ENABLING = 1
    """Drives requested, waiting until all four are operation enabled."""
    READY = 2
    """Enabled, at rest on the target."""
    MOVING = 3
    """Enabled, the profile is moving toward the target."""
    STOPPING = 4
    """Decelerating at the acceleration limit (quick stop or disable), then holding."""
    ERROR = 5
    """Drive fault, drive lost, following error or enable timeout; drives not commanded."""
