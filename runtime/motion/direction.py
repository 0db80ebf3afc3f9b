"""``MC_Direction``: the direction codes of the PLCopen motion blocks."""

from __future__ import annotations

from enum import IntEnum


class Direction(IntEnum):
    """``MC_Direction`` of PLCopen (INT); ``MC_MoveVelocity`` takes all but SHORTEST_WAY."""

    POSITIVE = 1
    SHORTEST_WAY = 2
    NEGATIVE = 3
    CURRENT = 4


def velocity_sign(direction: int, current_velocity: float) -> float | None:
    """+1.0 or -1.0 for an ``MC_MoveVelocity`` direction (CURRENT keeps the sign of
    ``current_velocity``, positive at rest); None for a direction it does not take."""
    if direction == Direction.POSITIVE:
        return 1.0
    if direction == Direction.NEGATIVE:
        return -1.0
    if direction == Direction.CURRENT:
        return -1.0 if current_velocity < 0.0 else 1.0
    return None
