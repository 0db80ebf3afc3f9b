"""The CANopen master's bus: python-can's bus under canopen's network, one SDO client
per node, the receiver's listeners subscribed."""

from __future__ import annotations

from collections.abc import Sequence

import can
import canopen
from canopen.sdo.client import SdoClient

from runtime.drivers.canopen.frame_receiver import SDO_RESPONSE_BASE, FrameReceiver
from runtime.drivers.canopen.node_link import NodeLink
from runtime.drivers.canopen.settings import MasterSettings
from runtime.errors import DriverError

NOTIFIER_POLL_S = 0.05
"""Receive-thread poll period: bounds how long ``close`` waits for the thread."""
NOTIFIER_SHUTDOWN_S = 2.0
"""How long disconnecting waits for the receive thread."""
SDO_REQUEST_BASE = 0x600
"""COB-ID of a node's SDO requests, less its node id."""


def build_network(config: MasterSettings, name: str, links: Sequence[NodeLink],
                  receiver: FrameReceiver) -> canopen.Network:
    """Open the bus, give every node its SDO client and subscribe the receiver (the
    network is not connected yet: no frame is received before ``connect``).

    Raises
    ------
    DriverError
        When python-can cannot open the interface.
    """
    try:
        bus = can.Bus(interface=config.interface, channel=config.channel,
                      bitrate=config.bitrate)
    except (can.CanError, OSError, ValueError, ImportError, TypeError) as err:
        raise DriverError(f"{name}: cannot open CAN interface {config.interface!r} "
                          f"channel {config.channel!r}: {err}") from err
    network = canopen.Network(bus)
    network.NOTIFIER_CYCLE = NOTIFIER_POLL_S
    network.NOTIFIER_SHUTDOWN_TIMEOUT = NOTIFIER_SHUTDOWN_S
    for link in links:
        n = link.node_id
        sdo = SdoClient(SDO_REQUEST_BASE + n, SDO_RESPONSE_BASE + n,  # type: ignore[no-untyped-call]
                        link.od)
        sdo.RESPONSE_TIMEOUT = config.sdo_timeout_ms / 1000.0
        sdo.MAX_RETRIES = 1
        sdo.network = network
        link.sdo = sdo
    receiver.subscribe(network)
    return network
