"""The program's SDO transfers (:mod:`.sdo_channel`), each on a helper thread, and the
blocking transfers of tools and tests between cycles.

Every transfer holds the node's SDO transfer (:meth:`FrameReceiver.sdo_transfer`), so
it never mixes with the boot's, the homing's or a profile write's.
"""

from __future__ import annotations

import struct
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager

from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from runtime.drivers.canopen.node_link import NodeLink
from runtime.drivers.canopen.object_dictionary import find_variable
from runtime.drivers.canopen.sdo_channel import (
    ABORT_GENERAL,
    ABORT_NO_OBJECT,
    ABORT_READ_ONLY,
    ABORT_TIMEOUT,
    ABORT_TYPE,
    SdoAnswer,
    SdoChannel,
)
from runtime.errors import DriverError

Transfer = Callable[[NodeLink], AbstractContextManager[None]]

CHANNEL_JOIN_S = 5.0
"""How long ``close`` waits for a program transfer under way."""


class ProgramSdo:
    """Serves a master's SDO channels and its blocking transfers.

    Parameters
    ----------
    name
        The master's device name (messages).
    channels
        The SDO channels of the master's settings.
    nodes
        The master's nodes by node id.
    transfer
        The exclusive SDO transfer on a node.
    closing
        Set when the master closes: no transfer starts any more.
    """

    def __init__(self, name: str, channels: Sequence[SdoChannel],
                 nodes: Mapping[int, NodeLink], transfer: Transfer,
                 closing: threading.Event) -> None:
        self.name = name
        self.channels = channels
        self._nodes = nodes
        self._transfer = transfer
        self._closing = closing

    def serve(self) -> None:
        """End of cycle: start one helper thread per new request."""
        if self._closing.is_set():
            return
        for ch in self.channels:
            request = ch.take_request()
            if request is None:
                continue
            ch.thread = threading.Thread(target=self._request, args=(ch, *request),
                                         name=f"canopen-sdo-{ch.name}", daemon=True)
            ch.thread.start()

    def join(self, deadline: float) -> None:
        """Virtual clock: wait until the ``time.monotonic()`` deadline for the transfers
        under way, so that the next latch answers them whatever the threads' speed."""
        for ch in self.channels:
            if ch.thread is not None:
                ch.thread.join(max(0.0, deadline - time.monotonic()))

    def close(self) -> None:
        """Wait (bounded) for the transfers under way."""
        for ch in self.channels:
            if ch.thread is not None:
                ch.thread.join(timeout=CHANNEL_JOIN_S)
                ch.thread = None

    def publish(self, now_s: float) -> None:
        """The answers that came into the channels' variables."""
        for ch in self.channels:
            ch.publish(now_s)

    def status(self) -> dict[str, dict[str, int]]:
        """Served and failed requests per channel."""
        return {ch.name: {"served": ch.served, "failed": ch.failed} for ch in self.channels}

    def _request(self, ch: SdoChannel, request: int, node_id: int, index: int,
                 subindex: int, write: bool, value: int) -> None:
        """Helper thread: one program SDO transfer; the answer carries the abort code."""
        link = self._nodes.get(node_id)
        if link is None or link.sdo is None or link.od is None or not link.state.active:
            ch.finish(SdoAnswer(request, ABORT_GENERAL))
            return
        var = find_variable(link.od, index, subindex)
        try:
            with self._transfer(link):
                if write:
                    if var is None:
                        ch.finish(SdoAnswer(request, ABORT_NO_OBJECT))
                        return
                    if not var.writable:
                        ch.finish(SdoAnswer(request, ABORT_READ_ONLY))
                        return
                    try:
                        data = bytes(var.encode_raw(value))
                    except (struct.error, TypeError, ValueError):
                        ch.finish(SdoAnswer(request, ABORT_TYPE))
                        return
                    link.sdo.download(index, subindex, data)
                    ch.finish(SdoAnswer(request))
                    return
                raw = bytes(link.sdo.upload(index, subindex))
        except SdoAbortedError as err:
            ch.finish(SdoAnswer(request, int(err.code)))
            return
        except SdoCommunicationError:
            ch.finish(SdoAnswer(request, ABORT_TIMEOUT))
            return
        decoded = var.decode_raw(raw) if var is not None else int.from_bytes(raw, "little")
        result = int(decoded) if isinstance(decoded, (int, float)) else 0
        ch.finish(SdoAnswer(request, 0, result))

    def download(self, node_id: int, index: int, subindex: int, data: bytes) -> None:
        """Blocking write of one object (see :meth:`CanopenMaster.sdo_download`)."""
        link = self._open_node(node_id)
        assert link.sdo is not None
        try:
            with self._transfer(link):
                link.sdo.download(index, subindex, data)
        except (SdoAbortedError, SdoCommunicationError) as err:
            raise DriverError(f"{link.label} (node {node_id}): writing "
                              f"0x{index:04X}sub{subindex}: {err}") from err

    def upload(self, node_id: int, index: int, subindex: int) -> bytes:
        """Blocking read of one object (see :meth:`CanopenMaster.sdo_upload`)."""
        link = self._open_node(node_id)
        assert link.sdo is not None
        try:
            with self._transfer(link):
                return bytes(link.sdo.upload(index, subindex))
        except (SdoAbortedError, SdoCommunicationError) as err:
            raise DriverError(f"{link.label} (node {node_id}): reading "
                              f"0x{index:04X}sub{subindex}: {err}") from err

    def _open_node(self, node_id: int) -> NodeLink:
        link = self._nodes.get(node_id)
        if link is None or link.sdo is None:
            raise DriverError(f"{self.name}: no open node {node_id}")
        return link
