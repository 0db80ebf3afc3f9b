"""SYNC (CiA 301): the frame a master sends to make drives latch and answer."""

from __future__ import annotations

DEFAULT_SYNC_COB_ID = 0x080


class SyncCounter:
    """Data of successive SYNC frames, with the optional counter of 0x1019.

    Parameters
    ----------
    overflow
        0 for SYNC frames without data (the usual case), else 2..240: the counter
        runs 1..overflow and is sent as one data byte.
    """

    def __init__(self, overflow: int = 0) -> None:
        if overflow != 0 and not 2 <= overflow <= 240:
            raise ValueError(f"expected a SYNC counter overflow of 0 or 2..240, found {overflow}")
        self.overflow = overflow
        self._counter = 0

    def next_data(self) -> bytes:
        """Data of the next SYNC frame."""
        if self.overflow == 0:
            return b""
        self._counter = self._counter % self.overflow + 1
        return bytes((self._counter,))
