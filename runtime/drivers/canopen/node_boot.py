"""Booting the CANopen master's nodes: NMT reset, boot-ups, identity check, SDO
configuration, start; an optional node that boots late is configured on a helper
thread (never in the cycle) and handed to the cycle through its inbox."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager

from runtime.drivers.canopen.heartbeat import HeartbeatConsumer
from runtime.drivers.canopen.identity import expected_identity, identity_mismatches
from runtime.drivers.canopen.nmt import NMT_COB_ID, BootupWatcher, NmtCommand, nmt_command_data
from runtime.drivers.canopen.node_link import NodeLink
from runtime.drivers.canopen.node_state import NodeState
from runtime.drivers.canopen.sdo_configuration import apply_writes
from runtime.drivers.canopen.settings import MasterSettings, NmtReset
from runtime.errors import DriverError
from runtime.faults import Severity

Report = Callable[[str, str, Severity], None]
Send = Callable[[int, bytes], bool]
Transfer = Callable[[NodeLink], AbstractContextManager[None]]

CONFIGURER_JOIN_S = 5.0
"""How long ``close`` waits for a late configuration under way."""


class NodeBoot:
    """Boot at open and late boot-ups of one master's nodes.

    Parameters
    ----------
    name
        The master's device name (messages).
    config
        The master's settings (NMT reset, boot timeout).
    links
        The nodes.
    bootups
        Boot-ups seen by the receiver.
    inbox_lock
        The lock of the nodes' inboxes (:attr:`FrameReceiver.cond`).
    transfer
        The exclusive SDO transfer on a node (:meth:`FrameReceiver.sdo_transfer`).
    send
        Sends one frame; False when it failed (reported by the master).
    report
        The master's fault report.
    closing
        Set when the master closes: no late configuration starts or starts a node.
    """

    def __init__(self, name: str, config: MasterSettings, links: Sequence[NodeLink],
                 bootups: BootupWatcher, inbox_lock: threading.Condition, transfer: Transfer,
                 send: Send, report: Report, closing: threading.Event) -> None:
        self.name = name
        self.config = config
        self.links = links
        self.bootups = bootups
        self.inbox_lock = inbox_lock
        self._by_node = {link.node_id: link for link in links}
        self._transfer = transfer
        self._send = send
        self._report = report
        self._closing = closing
        self._configurers: list[threading.Thread] = []

    def boot(self) -> None:
        """Reset every node, wait for the boot-ups, check, configure and start them.

        Raises
        ------
        DriverError
            A mandatory node that does not boot within ``boot_timeout_ms``, or whose
            configuration fails.
        """
        cfg = self.config
        nodes = [lk.node_id for lk in self.links]
        command = (NmtCommand.RESET_NODE if cfg.nmt_reset is NmtReset.NODE
                   else NmtCommand.RESET_COMMUNICATION)
        self.bootups.clear(nodes)
        for n in nodes:
            self._send(NMT_COB_ID, nmt_command_data(command, n))
        missing = self.bootups.wait(nodes, cfg.boot_timeout_ms / 1000.0)
        required = sorted(n for n in missing if self._by_node[n].settings.mandatory)
        if required:
            names = ", ".join(f"{self._by_node[n].settings.name} (node {n})" for n in required)
            raise DriverError(f"{self.name}: no boot-up within {cfg.boot_timeout_ms} ms "
                              f"from {names}")
        for n in sorted(missing):
            link = self._by_node[n]
            link.state = NodeState.MISSING
            self._report("node_missing",
                         f"{link.label} (node {n}, optional): no boot-up within "
                         f"{cfg.boot_timeout_ms} ms; configured when it boots",
                         Severity.WARNING)
        started = []
        for link in self.links:
            if link.state is NodeState.WAITING:
                link.state = self._configure(link)
                if link.state is NodeState.CONFIGURING:
                    started.append(link)
        for link in started:
            self._send(NMT_COB_ID, nmt_command_data(NmtCommand.START, link.node_id))
            link.state = NodeState.OPERATIONAL

    def _configure(self, link: NodeLink) -> NodeState:
        """Identity check then SDO configuration; CONFIGURING when ready to start.

        Raises
        ------
        DriverError
            When a mandatory node's configuration fails (an optional one is reported).
        """
        assert link.sdo is not None and link.plan is not None and link.od is not None
        try:
            with self._transfer(link):
                wrong = identity_mismatches(link.sdo, link.node_id,
                                            expected_identity(link.od, link.settings))
                if not wrong:
                    apply_writes(link.sdo, link.node_id, link.plan.writes)
        except DriverError as err:
            if link.settings.mandatory:
                raise
            self._report("node_config_failed", f"{link.label} (node {link.node_id}, "
                         f"optional): {err}", Severity.WARNING)
            return NodeState.FAILED
        if wrong:
            self._report("wrong_device", f"{link.label} (node {link.node_id}): wrong "
                         "device: " + "; ".join(wrong) + "; left unconfigured",
                         Severity.ERROR)
            return NodeState.WRONG_DEVICE
        return NodeState.CONFIGURING

    def start_late(self, link: NodeLink) -> None:
        """Cycle: start configuring an optional node whose boot-up arrived after open."""
        if link.state is not NodeState.MISSING or self._closing.is_set():
            return
        if not self.bootups.booted(link.node_id):
            return
        link.state = NodeState.CONFIGURING
        t = threading.Thread(target=self._configure_late, args=(link,),
                             name=f"canopen-configure-{link.node_id}", daemon=True)
        self._configurers = [c for c in self._configurers if c.is_alive()] + [t]
        t.start()

    def _configure_late(self, link: NodeLink) -> None:
        """Helper thread: an optional node booted after open; configure and start it."""
        try:
            state = self._configure(link)
        except DriverError as err:  # not raised for optional nodes, kept for safety
            self._report("node_config_failed", f"{link.label}: {err}", Severity.WARNING)
            state = NodeState.FAILED
        if state is NodeState.CONFIGURING and not self._closing.is_set():
            self._send(NMT_COB_ID, nmt_command_data(NmtCommand.START, link.node_id))
            state = NodeState.OPERATIONAL
        with self.inbox_lock:
            link.inbox.ready = state

    def take_ready(self, link: NodeLink, state: NodeState, heartbeat: HeartbeatConsumer,
                   now_s: float) -> None:
        """Cycle: the late configuration's outcome; an active node's PDOs and heartbeat
        supervision restart from here (``now_s``: the supervision clock)."""
        link.state = state
        if state.active:
            for rx in link.tpdos:
                rx.owed_base = rx.rx_count
                rx.last_read = rx.rx_count
            link.missed = 0
            heartbeat.restart(link.node_id, now_s)
            self._report("node_configured", f"{link.label} (node {link.node_id}): booted "
                         "late, configured and started", Severity.INFO)

    def join(self) -> None:
        """Wait (bounded) for the late configurations under way (at close)."""
        for t in self._configurers:
            t.join(timeout=CONFIGURER_JOIN_S)
        self._configurers = []
