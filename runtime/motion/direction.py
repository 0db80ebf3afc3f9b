"""``MC_Direction``: the direction codes of the PLCopen motion blocks."""

from __future__ import annotations

from enum import IntEnum


class Direction(IntEnum):
    """``MC_Direction`` of PLCopen (INT); ``MC_MoveVelocity`` takes all but SHORTEST_WAY."""

    POSITIVE = 1
    SHORTEST_WAY = 2
    NEGATIVE = 3
    CURRENT = 4
