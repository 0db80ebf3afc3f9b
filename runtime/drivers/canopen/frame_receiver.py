"""The CANopen master's receive side: bus listener callbacks and what the cycle takes.

The callbacks run on canopen's notifier thread and only store data under one lock
(:attr:`FrameReceiver.cond`); the cycle takes it once per cycle (:meth:`take`) and
waits for the TPDOs owed for the last SYNC only in :meth:`tpdos_in`, bounded by its
deadline. SDO responses reach a node's SDO client only inside :meth:`sdo_transfer`;
malformed frames are counted per node (:class:`MalformedFrames`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import canopen

from runtime.drivers.canopen.emcy import EMCY_COB_BASE, EmcyMessage, decode_emcy
from runtime.drivers.canopen.heartbeat import HeartbeatConsumer
from runtime.drivers.canopen.malformed_frames import FrameProblem
from runtime.drivers.canopen.nmt import HEARTBEAT_COB_BASE, BootupWatcher, decode_heartbeat
from runtime.drivers.canopen.node_link import NodeLink, ReceivedPdo
from runtime.drivers.canopen.node_state import NodeState

SDO_RESPONSE_BASE = 0x580
"""COB-ID of a node's SDO responses, less its node id."""


@dataclass
class NodeFrames:
    """What the cycle took of one node: each TPDO's frame count and data, the EMCYs
    and the late configuration's outcome."""

    link: NodeLink
    tpdos: list[tuple[ReceivedPdo, int, bytes]]
    emcy: list[EmcyMessage]
    ready: NodeState | None


class FrameReceiver:
    """Listener callbacks for every node of one master, and the lock they write under.

    Parameters
    ----------
    links
        The master's nodes.
    bootups
        Told of every valid heartbeat (boot-ups at open and late).
    heartbeat
        The heartbeat consumer, told of every valid heartbeat.
    """

    def __init__(self, links: Sequence[NodeLink], bootups: BootupWatcher,
                 heartbeat: HeartbeatConsumer) -> None:
        self.links = links
        self.cond = threading.Condition()
        """Guards every node's inbox, TPDO frames and :attr:`syncs`."""
        self.syncs = 0
        """SYNCs sent (the TPDOs owed)."""
        self._by_node = {link.node_id: link for link in links}
        self._by_tpdo: dict[int, tuple[NodeLink, ReceivedPdo]] = {}
        self.bootups = bootups
        self._heartbeat = heartbeat

    def subscribe(self, network: canopen.Network) -> None:
        """Listen to every node's SDO responses, heartbeat, EMCY and TPDOs."""
        for link in self.links:
            n = link.node_id
            network.subscribe(SDO_RESPONSE_BASE + n, self._on_sdo_response)
            network.subscribe(HEARTBEAT_COB_BASE + n, self._on_heartbeat)
            network.subscribe(EMCY_COB_BASE + n, self._on_emcy)
            for rx in link.tpdos:
                self._by_tpdo[rx.cob_id] = (link, rx)
                network.subscribe(rx.cob_id, self._on_tpdo)

    def count_sync(self) -> None:
        """One more SYNC sent: each awaited TPDO owes one more frame."""
        with self.cond:
            self.syncs += 1

    # ------------------------------------------------------------------ cycle side

    def take(self) -> list[NodeFrames]:
        """Every node's frames since the last call; what is owed restarts from here."""
        with self.cond:
            out = []
            for link in self.links:
                frames = [(rx, rx.rx_count, rx.rx_data) for rx in link.tpdos]
                emcy, ready = link.inbox.take()
                out.append(NodeFrames(link, frames, emcy, ready))
                for rx in link.tpdos:
                    rx.owed_base = rx.rx_count - self.syncs
        return out

    def tpdos_in(self, deadline: float) -> bool:
        """Wait until every node still communicating answered the last SYNC, or the
        ``time.monotonic()`` deadline; False when some TPDO is still missing."""
        with self.cond:
            while True:
                pending = [rx for lk in self.links if not lk.comm_lost for rx in lk.tpdos
                           if rx.plan.awaited and rx.rx_count - rx.owed_base < self.syncs]
                if not pending:
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.cond.wait(left)

    @contextmanager
    def sdo_transfer(self, link: NodeLink) -> Iterator[None]:
        """SDO responses are taken only inside this block: stale ones are dropped first,
        and any that arrive outside a transfer are counted and dropped."""
        assert link.sdo is not None
        with link.sdo_lock:
            with self.cond:
                link.inbox.sdo_active = True
            while not link.sdo.responses.empty():
                link.sdo.responses.get_nowait()
                link.malformed.count(FrameProblem.SDO_UNSOLICITED)
            try:
                yield
            finally:
                with self.cond:
                    link.inbox.sdo_active = False

    # ------------------------------------------------------------------ receive thread

    def _on_tpdo(self, can_id: int, data: bytearray, timestamp: float) -> None:
        owner = self._by_tpdo.get(can_id)
        if owner is None:
            return
        link, rx = owner
        if len(data) < rx.plan.layout.size_bytes:
            link.malformed.count(FrameProblem.PDO_LENGTH)
            return
        with self.cond:
            rx.rx_count += 1
            rx.rx_data = bytes(data)
            self.cond.notify_all()

    def _on_sdo_response(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._by_node.get(can_id - SDO_RESPONSE_BASE)
        if link is None or link.sdo is None:
            return
        with self.cond:
            active = link.inbox.sdo_active
        if active:
            link.sdo.on_response(can_id, data, timestamp)  # type: ignore[no-untyped-call]
        else:
            link.malformed.count(FrameProblem.SDO_UNSOLICITED)

    def _on_heartbeat(self, can_id: int, data: bytearray, timestamp: float) -> None:
        node_id = can_id - HEARTBEAT_COB_BASE
        link = self._by_node.get(node_id)
        state = decode_heartbeat(data)
        if state is None:
            # A frame of the wrong length or state is no sign of life.
            if link is not None:
                link.malformed.count(FrameProblem.HEARTBEAT_LENGTH if len(data) != 1
                                     else FrameProblem.HEARTBEAT_STATE)
            return
        self.bootups.on_heartbeat(node_id, state)
        self._heartbeat.on_heartbeat(node_id, state)

    def _on_emcy(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._by_node.get(can_id - EMCY_COB_BASE)
        if link is None:
            return
        msg = decode_emcy(can_id - EMCY_COB_BASE, data)
        if msg is None:
            link.malformed.count(FrameProblem.EMCY_TOO_SHORT)
            return
        with self.cond:
            link.inbox.add_emcy(msg)
