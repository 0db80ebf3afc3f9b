"""NMT (CiA 301 network management): commands, states and boot-up detection."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from enum import Enum

NMT_COB_ID = 0x000
HEARTBEAT_COB_BASE = 0x700


class NmtCommand(Enum):
    """NMT command specifiers (first byte of the NMT frame)."""

    START = 0x01
    STOP = 0x02
    ENTER_PRE_OPERATIONAL = 0x80
    RESET_NODE = 0x81
    RESET_COMMUNICATION = 0x82


class NmtState(Enum):
    """NMT states as carried by heartbeat frames (bit 7, the toggle bit, removed)."""

    BOOT_UP = 0x00
    STOPPED = 0x04
    OPERATIONAL = 0x05
    PRE_OPERATIONAL = 0x7F


def nmt_command_data(command: NmtCommand, node_id: int) -> bytes:
    """Data of the NMT frame (COB-ID 0) that sends ``command`` to ``node_id`` (0 = all)."""
    if not 0 <= node_id <= 127:
        raise ValueError(f"expected a node id 0..127, found {node_id}")
    return bytes((command.value, node_id))


def decode_heartbeat(data: bytes | bytearray) -> NmtState | None:
    """The NMT state of a heartbeat or boot-up frame, None when malformed.

    CiA 301 heartbeats carry exactly one byte; any other length is malformed.
    """
    if len(data) != 1:
        return None
    try:
        return NmtState(data[0] & 0x7F)
    except ValueError:
        return None


class BootupWatcher:
    """Collects boot-up frames so that a master can wait for a set of nodes, bounded.

    Feed it from the bus listener with :meth:`on_heartbeat`; it is thread-safe.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._booted: set[int] = set()

    def clear(self, node_ids: Iterable[int]) -> None:
        """Forget earlier boot-ups of ``node_ids`` (call before sending the reset)."""
        with self._cond:
            self._booted.difference_update(node_ids)

    def on_heartbeat(self, node_id: int, state: NmtState | None) -> None:
        """Record a heartbeat-channel frame; only boot-ups count."""
        if state is NmtState.BOOT_UP:
            with self._cond:
                self._booted.add(node_id)
                self._cond.notify_all()

    def booted(self, node_id: int) -> bool:
        """Whether a boot-up of ``node_id`` arrived since the last :meth:`clear`."""
        with self._cond:
            return node_id in self._booted

    def wait(self, node_ids: Iterable[int], timeout_s: float) -> set[int]:
        """Wait until every node booted or ``timeout_s`` (real time) passed.

        Returns
        -------
        set of int
            The nodes that did not boot (empty on success).
        """
        wanted = set(node_ids)
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not wanted <= self._booted:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
            return wanted - self._booted
