"""CANopen master: CiA 402 drives in cyclic synchronous position mode and any other node.

One cycle, as the PLC drives it::

    await_inputs(timeout_s)   # virtual clock only: the TPDOs owed for the last SYNC
    read_inputs(now_s)        # latch the TPDOs into variables, supervise, report faults
    ... function blocks ...
    write_outputs(now_s)      # one controlword per drive (Cia402Axis), RPDOs, SYNC

Each node has up to four RPDOs and four TPDOs mapped to process-image variables (see
:mod:`runtime.drivers.canopen.node_mapping`); a CiA 402 drive's controlword, target,
statusword and position are its role variables. Before configuration the master
checks each node's device type and identity; a wrong device is a fault and stays
unconfigured. An optional node missing at boot is a warning and is configured when
its boot-up arrives (on a helper thread, never in the cycle).

The cyclic exchange is done on raw frames: bus listener callbacks (canopen's notifier
thread) only store data under a lock, and the cycle methods never wait except in
``await_inputs``, bounded by its timeout. Malformed frames (short EMCY, heartbeats of
the wrong length or state, SDO responses nobody asked for, short TPDOs) are counted
per node and reported once as a warning.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import can
import canopen

from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.canopen.can_network import build_network
from runtime.drivers.canopen.drive_homing import CanopenDriveHoming
from runtime.drivers.canopen.drive_link import DriveLink
from runtime.drivers.canopen.frame_receiver import FrameReceiver
from runtime.drivers.canopen.heartbeat import HeartbeatConsumer
from runtime.drivers.canopen.nmt import HEARTBEAT_COB_BASE, BootupWatcher, NmtState
from runtime.drivers.canopen.node_boot import NodeBoot
from runtime.drivers.canopen.node_inputs import NodeInputs
from runtime.drivers.canopen.node_link import NodeLink
from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.drivers.canopen.open_checks import interface_issues
from runtime.drivers.canopen.program_sdo import ProgramSdo
from runtime.drivers.canopen.receive_guard import ReceiveGuard
from runtime.drivers.canopen.sdo_channel import SdoChannel
from runtime.drivers.canopen.sdo_configuration import plan_drive
from runtime.drivers.canopen.settings import (
    MASTER_SCHEMA,
    MasterSettings,
    Profile,
)
from runtime.drivers.canopen.sync import SyncCounter
from runtime.drivers.canopen.validation import check_master_settings, declare_master_variables
from runtime.drivers.cia402.homing import HomingSetup
from runtime.drivers.cia402.roles import DriveVariables
from runtime.errors import DriverError
from runtime.faults import Severity
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record

TPDO_ANSWER_SHARE = 0.25
"""Share of the SYNC period a node has to answer a SYNC before a missing TPDO counts
as missed (real clock). A latch that comes sooner after the SYNC (the PLC's own cycle
ran late and the next one catches up) finds the TPDO not yet owed: STALE, not missed,
so the host's lateness is not counted against the node; a silent node is still missed
at the next latch that comes in time."""


class CanopenMaster(Driver):
    """CANopen master: CiA 402 drives in CSP with SYNC-synchronous PDOs, and any node.

    Settings: see :data:`runtime.drivers.canopen.settings.MASTER_SCHEMA`. Each drive
    ``D`` of device ``N`` owns the variables ``N.D.<role>`` of
    :class:`runtime.drivers.cia402.roles.DriveRole`; every mapped object of a node
    ``X`` owns ``N.X.<variable>``.

    A thin driver over its parts: a :class:`NodeLink` per node (a :class:`DriveLink`
    for a CiA 402 drive), the :class:`FrameReceiver` (bus listener callbacks),
    :class:`NodeBoot` (boot and late boot-ups), :class:`NodeInputs` (latch, supervise,
    publish) and :class:`ProgramSdo` (the program's SDO channels).
    """

    kind: ClassVar[str] = "canopen"
    settings_schema: ClassVar[Record] = MASTER_SCHEMA

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """The CiA 402 role variables of every drive and the variables of mapped objects."""
        return declare_master_variables(name, settings)

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> list[tuple[str, str]]:
        """The interface python-can must know; EDS files, profiles, PDO mappings and
        heartbeat times of every node (what ``open`` would refuse)."""
        return interface_issues(settings) + check_master_settings(settings)

    def __init__(
        self,
        name: str,
        settings: Mapping[str, Any],
        image: ProcessImage,
        report: FaultReport,
    ) -> None:
        super().__init__(name, settings, image, report)
        self.config: MasterSettings = MasterSettings.from_settings(settings)
        period_ms = self.config.sync_period_ms
        self._links: list[NodeLink] = []
        for d in self.config.drives:
            drive = DriveLink(
                f"{name}.{d.name}", DriveVariables.resolve(image, name, d.name), d.mode,
                enable_timeout_cycles=max(1, round(d.enable_timeout_ms / period_ms)),
            ) if d.profile is Profile.CIA402 else None
            self._links.append(NodeLink(settings=d, drive=drive))
        self._by_node = {link.node_id: link for link in self._links}
        self._network: canopen.Network | None = None
        self._heartbeat = HeartbeatConsumer([lk.node_id for lk in self._links],
                                            self.config.heartbeat_consumer_ms)
        self._receiver = FrameReceiver(self._links, BootupWatcher(), self._heartbeat)
        self._closing = threading.Event()
        self._boot = NodeBoot(name, self.config, self._links, self._receiver.bootups,
                              self._receiver.cond, self._receiver.sdo_transfer, self._send,
                              self.report, self._closing)
        self._inputs = NodeInputs(self.config, self.report)
        self._program_sdo = ProgramSdo(
            name, [SdoChannel.resolve(image, name, c) for c in self.config.sdo_channels],
            self._by_node, self._receiver.sdo_transfer, self._closing)
        self._sync = SyncCounter()
        self._armed = False
        self._sync_sent_s = float("-inf")  # answer_clock() of the last SYNC
        self.answer_clock: Callable[[], float] = time.perf_counter
        """Real-time source (s) of the SYNC-age check (see TPDO_ANSWER_SHARE)."""
        self._answers_awaited = False  # virtual clock: await_inputs waited for them
        self._supervision_s = 0.0
        self._bus_error_reported = False
        self._receive_error: str | None = None
        """Why the CAN receive thread stopped (set on that thread, reported once)."""
        self._read_started_s = 0.0
        self._next_heartbeat_s = 0.0

    # ------------------------------------------------------------------ open / close

    def open(self) -> None:
        """Connect, reset and boot the nodes, check and configure them by SDO, start them.

        Bounded by ``boot_timeout_ms`` for the boot-ups and ``sdo_timeout_ms`` per SDO
        transfer. A wrong device is reported as an ERROR fault and left unconfigured;
        an optional node that does not boot is a WARNING.

        Raises
        ------
        DriverError
            On an EDS problem (node, index, subindex named), a bus that cannot be
            opened, a mandatory node that does not boot, or a refused configuration
            write of a mandatory node.
        """
        if self._network is not None:
            raise DriverError(f"{self.name}: already open")
        for link in self._links:
            link.od = load_eds(link.settings.eds, link.node_id)
            link.plan = plan_drive(link.od, link.settings, self.config, self.name)
            link.bind_pdos(self.image)
        self._connect()
        try:
            self._boot.boot()
            self._armed = False
            # One SYNC without RPDOs primes the TPDO values (position_actual), so that
            # the first cycle's target can start from where the drive stands.
            self._send_sync()
            self._receiver.tpdos_in(time.monotonic() + self.config.sdo_timeout_ms / 1000.0)
            self.quality = Quality.GOOD
        except BaseException:
            self.close()
            raise

    def _connect(self) -> None:
        network = build_network(self.config, self.name, self._links, self._receiver)
        bus = network.bus
        self._network = network
        # canopen types the list as its own listener; the notifier takes any can.Listener.
        network.listeners.append(ReceiveGuard(bus, self._receive_failed))  # type: ignore[arg-type]
        try:
            network.connect()
        except (can.CanError, OSError) as err:
            raise DriverError(f"{self.name}: cannot start the CAN receiver: {err}") from err

    def _receive_failed(self, err: Exception) -> None:
        # On the notifier's thread: the cycle reports it (read_inputs).
        self._receive_error = f"{type(err).__name__}: {err}"

    def close(self) -> None:
        """Quick-stop drives still enabled, stop the receiver, shut the bus (idempotent)."""
        network = self._network
        if network is None:
            return
        self._closing.set()
        self._boot.join()
        self._program_sdo.close()
        if any(d.axis.operation_enabled and not d.sup.quick_stop for d in self._drives()):
            self.enter_safe_state()
        self._network = None
        bus = network.bus
        try:
            network.disconnect()
        except Exception as err:  # a failing notifier or bus must not stop the shutdown
            self.stats.errors += 1
            self.report("close_error", f"{self.name}: closing the CAN bus: {err}",
                        Severity.WARNING)
            if bus is not None:
                # The interface's shutdown failed (its peer is gone): python-can's own
                # bookkeeping still runs, or the bus retries (and prints) when collected.
                with contextlib.suppress(Exception):
                    can.BusABC.shutdown(bus)
        self.quality = Quality.BAD

    def _drives(self) -> list[DriveLink]:
        return [link.drive for link in self._links if link.drive is not None]

    # ------------------------------------------------------------------ cycle

    def await_inputs(self, timeout_s: float) -> bool:
        """Wait (bounded) until every node still communicating answered the last SYNC.

        Returns
        -------
        bool
            False when some TPDO did not arrive within ``timeout_s`` of real time.
        """
        self._answers_awaited = True
        deadline = time.monotonic() + max(0.0, timeout_s)
        # Virtual clock: an SDO request of the program is answered by the next latch,
        # so that a run does not depend on how fast the helper thread was.
        self._program_sdo.join(deadline)
        for drive in self._drives():
            drive.join(deadline - time.monotonic())
        if self._receiver.tpdos_in(deadline):
            return True
        self.stats.timeouts += 1
        return False

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for the TPDOs answering the last SYNC."""
        return self._receiver.tpdos_in(time.monotonic() + max(0.0, timeout_s))

    def read_inputs(self, now_s: float) -> None:
        """Latch the TPDOs received since the last SYNC and supervise every node."""
        self._read_started_s = time.perf_counter()
        self.now_s = now_s
        if self._receive_error is not None and not self._bus_error_reported:
            self._bus_error_reported = True
            self.quality = Quality.BAD
            self.report("bus_error", f"{self.name}: receiving stopped: {self._receive_error}")
        # Heartbeats are supervised on the time of the cycles that ran: a stall of the
        # PLC's own host (cycles skipped) must not count against a node, whose frames
        # wait in the receive queue meanwhile.
        if self._armed:
            self._supervision_s += self.config.sync_period_ms / 1000.0
        self._heartbeat.set_clock(self._supervision_s)
        if not self._armed:
            self._heartbeat.arm(self._supervision_s)
            self._armed = True
        taken = self._receiver.take()
        for frames in taken:
            if frames.ready is not None:
                # Restarts the node's heartbeat clock: before lost().
                self._boot.take_ready(frames.link, frames.ready, self._heartbeat,
                                      self._supervision_s)
        lost_nodes = set(self._heartbeat.lost(self._supervision_s))
        owed = self._answers_awaited or (
            self.answer_clock() - self._sync_sent_s
            >= TPDO_ANSWER_SHARE * self.config.sync_period_ms / 1000.0)
        worst = Quality.GOOD
        for frames in taken:
            link = frames.link
            self._boot.start_late(link)
            quality = self._inputs.latch(frames, owed)
            self._inputs.supervise_heartbeat(
                link, link.node_id in lost_nodes and link.state.active)
            for msg in frames.emcy:
                self._inputs.handle_emcy(link, msg, self.now_s)
            self.stats.errors += self._inputs.supervise_frames(link)
            if link.comm_lost:
                quality = Quality.BAD
            if link.counts:
                worst = max(worst, quality)
            self._inputs.publish(link, now_s)
        self._program_sdo.publish(now_s)
        self.quality = worst if self._network is not None else Quality.BAD
        self.stats.reads += 1
        self.cycle += 1

    def write_outputs(self, now_s: float) -> None:
        """One controlword per drive from its axis, the RPDOs, the master heartbeat,
        then the SYNC."""
        self.now_s = now_s
        self._heartbeat.set_clock(self._supervision_s)
        if self._network is None:
            return
        ok = True
        for link in self._links:
            word = self._step_drive(link)
            if link.state.active:
                target = link.drive.target() if link.drive is not None else 0
                ok = self._send_rpdos(link, word, target) and ok
        self._produce_heartbeat()
        self._program_sdo.serve()
        ok = self._send_sync() and ok
        if ok:
            self.stats.writes += 1
        self.stats.last_exchange_ms = (time.perf_counter() - self._read_started_s) * 1000.0

    def _step_drive(self, link: NodeLink) -> int:
        """The drive's controlword of this cycle (0 for a node that is no drive)."""
        if link.drive is None:
            return 0
        return link.drive.step(link.missed == 0 and not link.comm_lost, link.comm_lost,
                               link.sdo, link.od, lambda: self._receiver.sdo_transfer(link),
                               self.report)

    def _produce_heartbeat(self) -> None:
        period_ms = self.config.heartbeat_producer_ms
        if period_ms <= 0:
            return
        if self._supervision_s + 1e-9 >= self._next_heartbeat_s:
            self._next_heartbeat_s = self._supervision_s + period_ms / 1000.0
            self._send(HEARTBEAT_COB_BASE + self.config.master_node_id,
                       bytes((NmtState.OPERATIONAL.value,)))

    def _send_rpdos(self, link: NodeLink, word: int, target: int) -> bool:
        for tx in link.rpdos:
            tx.take_outputs()
        if link.drive is not None:
            link.drive.put_outputs([tx.values for tx in link.rpdos], word, target)
        ok = True
        for tx in link.rpdos:
            ok = self._send(tx.plan.layout.cob_id, tx.plan.layout.pack(tx.values)) and ok
        return ok

    def _send_sync(self) -> bool:
        self._receiver.count_sync()
        self._sync_sent_s = self.answer_clock()
        return self._send(self.config.sync_cob_id, self._sync.next_data())

    def _send(self, cob_id: int, data: bytes) -> bool:
        network = self._network
        if network is None:
            return False
        try:
            network.send_message(cob_id, data)
        except Exception as err:
            # python-can's contract is CanError, but plug-in interfaces break it
            # (python-can-remote raises its WebsocketClosed): a failed send is a bus
            # error whatever the interface raised.
            self.stats.errors += 1
            self.quality = Quality.BAD
            if not self._bus_error_reported:
                self._bus_error_reported = True
                self.report("bus_error", f"{self.name}: sending 0x{cob_id:03X}: {err}")
            return False
        return True

    # ------------------------------------------------------------------ safety

    def enter_safe_state(self) -> None:
        """Quick stop every drive now; the next cycles then disable voltage.

        Sends one quick-stop (or disable-voltage) controlword per drive and a SYNC
        immediately, so that the drives react even when no further cycle runs. Other
        nodes' RPDOs go out with the outputs' present values (the PLC writes the safe
        values in the cycles that follow). Each drive stays inhibited until its enable
        request drops or the operator acknowledges (see
        :class:`runtime.drivers.cia402.supervision.DriveSupervision`).
        """
        for drive in self._drives():
            drive.sup.enter_safe_state()
        if self._network is None:
            return
        for link in self._links:
            if not link.state.active:
                continue
            word = self._step_drive(link)
            self._send_rpdos(link, word, link.drive.position if link.drive is not None else 0)
        self._send_sync()

    def safe_state_reached(self) -> bool:
        """Every drive de-energized, or out of reach (then nothing more can be sent);
        nodes without a CiA 402 axis (I/O modules) have no stop to wait for."""
        return all(link.drive is None or link.comm_lost or not link.state.active
                   or link.drive.axis.de_energized for link in self._links)

    def _drive_named(self, drive: str) -> DriveLink:
        found = next((k.drive for k in self._links
                      if k.settings.name == drive and k.drive is not None), None)
        if found is None:
            raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")
        return found

    def hand_drive_faults_to_axis(self, drive: str, axis: str) -> None:
        """The drive's own faults (its Fault state, statusword bit 13, its EMCY) are
        the ErrorStop of PLCopen axis ``axis``: reported as WARNINGs."""
        self._drive_named(drive).sup.hand_faults_to_axis(axis)

    def configure_drive_homing(self, drive: str, setup: HomingSetup) -> None:
        """Drive ``drive`` homes by itself (mode 6) with ``setup`` while its
        ``homing_start`` is TRUE (see :mod:`runtime.drivers.cia402.homing`)."""
        found = self._drive_named(drive)
        found.homing = CanopenDriveHoming(found.label, setup, found.mode.value)

    def acknowledge(self) -> None:
        """Operator acknowledge: fault reset (bit 7 edge) and re-arm fault reporting."""
        self._bus_error_reported = False
        for link in self._links:
            if link.drive is not None:
                link.drive.sup.acknowledge()
            link.rearm()

    # ------------------------------------------------------------------ acyclic SDO

    def sdo_download(self, node_id: int, index: int, subindex: int, data: bytes) -> None:
        """Write one object of a node by SDO; blocks up to ``sdo_timeout_ms``.

        Between cycles only (a tool, a test), as :meth:`sdo_upload`.

        Raises
        ------
        DriverError
            Unknown node, closed master, SDO abort (with its CiA 301 code) or timeout.
        """
        if self._network is None:
            raise DriverError(f"{self.name}: no open node {node_id}")
        self._program_sdo.download(node_id, index, subindex, data)

    def sdo_upload(self, node_id: int, index: int, subindex: int = 0) -> bytes:
        """Read one object of a node by SDO; blocks up to ``sdo_timeout_ms``.

        Between cycles only (a tool, a test, a driver-side request queue): never
        from a function block.

        Raises
        ------
        DriverError
            Unknown node, closed master, SDO abort (with its CiA 301 code) or timeout.
        """
        if self._network is None:
            raise DriverError(f"{self.name}: no open node {node_id}")
        return self._program_sdo.upload(node_id, index, subindex)

    # ------------------------------------------------------------------ status

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters and the state of every node."""
        out = super().status()
        drives: dict[str, Any] = {}
        nodes: dict[str, Any] = {}
        for link in self._links:
            (drives if link.drive is not None else nodes)[link.settings.name] = link.status()
        out["drives"] = drives
        out["nodes"] = nodes
        out["sdo_channels"] = self._program_sdo.status()
        out["safe_state"] = any(d.sup.quick_stop or d.sup.inhibited for d in self._drives())
        return out
