"""Heartbeat consumer (CiA 301): watch that each node's heartbeat keeps coming."""

from __future__ import annotations

import threading
from dataclasses import dataclass

from runtime.drivers.canopen.nmt import NmtState


@dataclass
class _Seen:
    state: NmtState | None = None
    stamp_s: float | None = None


class HeartbeatConsumer:
    """Heartbeat supervision of a set of nodes, on the PLC's clock.

    Receptions are stamped with the clock value the master last saw (the cycle time),
    not with wall time, so that supervision is deterministic on the virtual clock and
    quantised to one cycle on the real one.

    Parameters
    ----------
    node_ids
        Supervised nodes.
    timeout_ms
        Consumer time: a node is lost when no heartbeat came for longer than this.
        0 disables supervision.
    """

    def __init__(self, node_ids: list[int], timeout_ms: float) -> None:
        self.timeout_ms = timeout_ms
        self._lock = threading.Lock()
        self._seen = {n: _Seen() for n in node_ids}
        self._clock_s = 0.0
        self._armed_s: float | None = None

    def set_clock(self, now_s: float) -> None:
        """The clock value stamped on the next receptions (the current cycle time)."""
        self._clock_s = now_s

    def arm(self, now_s: float) -> None:
        """Start supervision at ``now_s``: nodes not heard since count from here."""
        with self._lock:
            self._armed_s = now_s
            for seen in self._seen.values():
                seen.stamp_s = None

    def on_heartbeat(self, node_id: int, state: NmtState | None) -> None:
        """Record one heartbeat (called from the bus listener thread)."""
        with self._lock:
            seen = self._seen.get(node_id)
            if seen is not None:
                seen.state = state
                seen.stamp_s = self._clock_s

    def restart(self, node_id: int, now_s: float) -> None:
        """Supervise ``node_id`` afresh from ``now_s`` (a node that joined late)."""
        with self._lock:
            seen = self._seen.get(node_id)
            if seen is not None:
                seen.stamp_s = now_s

    def state(self, node_id: int) -> NmtState | None:
        """Last NMT state heard from ``node_id``."""
        with self._lock:
            return self._seen[node_id].state

    def lost(self, now_s: float) -> list[int]:
        """Nodes whose heartbeat is overdue at ``now_s`` (empty when not armed)."""
        if self.timeout_ms <= 0 or self._armed_s is None:
            return []
        limit_s = self.timeout_ms / 1000.0
        out = []
        with self._lock:
            for node_id, seen in self._seen.items():
                last = self._armed_s if seen.stamp_s is None else max(seen.stamp_s,
                                                                      self._armed_s)
                # A tiny tolerance keeps 0.03 - 0.0 > 0.03 from flipping on rounding.
                if now_s - last > limit_s + 1e-9:
                    out.append(node_id)
        return out
