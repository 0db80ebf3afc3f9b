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
import struct
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, ClassVar

import can
import canopen
from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.client import SdoClient
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.canopen.drive_homing import CanopenDriveHoming
from runtime.drivers.canopen.emcy import EMCY_COB_BASE, EmcyMessage, EmcyRecord, decode_emcy
from runtime.drivers.canopen.heartbeat import HeartbeatConsumer
from runtime.drivers.canopen.identity import expected_identity, identity_mismatches
from runtime.drivers.canopen.malformed_frames import FrameProblem, MalformedFrames
from runtime.drivers.canopen.nmt import (
    HEARTBEAT_COB_BASE,
    NMT_COB_ID,
    BootupWatcher,
    NmtCommand,
    NmtState,
    decode_heartbeat,
    nmt_command_data,
)
from runtime.drivers.canopen.node_mapping import PdoPlan
from runtime.drivers.canopen.node_state import NodeState
from runtime.drivers.canopen.object_dictionary import find_variable, load_eds
from runtime.drivers.canopen.open_checks import interface_issues
from runtime.drivers.canopen.pdo_mapping import PdoDirection
from runtime.drivers.canopen.profile_writer import PV_OBJECTS, ProfileWriter
from runtime.drivers.canopen.receive_guard import ReceiveGuard
from runtime.drivers.canopen.sdo_channel import (
    ABORT_GENERAL,
    ABORT_NO_OBJECT,
    ABORT_READ_ONLY,
    ABORT_TIMEOUT,
    ABORT_TYPE,
    SdoAnswer,
    SdoChannel,
)
from runtime.drivers.canopen.sdo_configuration import (
    CONTROLWORD,
    POSITION_ACTUAL,
    STATUSWORD,
    TARGET_POSITION,
    DrivePlan,
    apply_writes,
    plan_drive,
)
from runtime.drivers.canopen.settings import (
    MASTER_SCHEMA,
    DriveMode,
    DriveSettings,
    MasterSettings,
    NmtReset,
    Profile,
    parse_settings,
)
from runtime.drivers.canopen.sync import SyncCounter
from runtime.drivers.canopen.validation import check_master_settings, declare_master_variables
from runtime.drivers.cia402.axis import Cia402Axis
from runtime.drivers.cia402.controlword import Command, controlword
from runtime.drivers.cia402.homing import HomingSetup, HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State, decode_state, state_code
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.errors import DriverError
from runtime.faults import Severity
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record

NOTIFIER_POLL_S = 0.05
"""Receive-thread poll period: bounds how long ``close`` waits for the thread."""
TPDO_ANSWER_SHARE = 0.25
"""Share of the SYNC period a node has to answer a SYNC before a missing TPDO counts
as missed (real clock). A latch that comes sooner after the SYNC (the PLC's own cycle
ran late and the next one catches up) finds the TPDO not yet owed: STALE, not missed,
so the host's lateness is not counted against the node; a silent node is still missed
at the next latch that comes in time."""

EMCY_QUEUE = 64
"""EMCY frames kept between two cycles: a babbling node must not eat memory."""
EMCY_HISTORY = 16
"""EMCY frames kept per node for the status (newest last)."""


@dataclass
class _RxPdo:
    """One TPDO as the master receives it."""

    plan: PdoPlan
    variables: list[tuple[int, Variable, int | None]]
    # Written by the receive thread (under the master's lock).
    rx_count: int = 0
    rx_data: bytes = b""
    # Cycle-thread state.
    owed_base: int = 0
    last_read: int = 0
    values: list[int | float] = field(default_factory=list)
    fresh: bool = False

    @property
    def cob_id(self) -> int:
        return self.plan.layout.cob_id


@dataclass
class _TxPdo:
    """One RPDO as the master sends it."""

    plan: PdoPlan
    variables: list[tuple[int, Variable, int | None]]
    values: list[int | float]


@dataclass
class _Link:
    """Everything the master keeps about one node."""

    settings: DriveSettings
    variables: DriveVariables | None
    sup: DriveSupervision | None
    od: ObjectDictionary | None = None
    plan: DrivePlan | None = None
    sdo: SdoClient | None = None
    tpdos: list[_RxPdo] = field(default_factory=list)
    rpdos: list[_TxPdo] = field(default_factory=list)
    state: NodeState = NodeState.WAITING
    # Written by the receive thread (under the master's lock).
    emcy: list[EmcyMessage] = field(default_factory=list)
    sdo_active: bool = False
    sdo_lock: threading.Lock = field(default_factory=threading.Lock)
    malformed: MalformedFrames = field(default_factory=MalformedFrames)
    # Written by the late-configuration thread, taken by the cycle.
    ready: NodeState | None = None
    # Cycle-thread state.
    missed: int = 0
    statusword: int | None = None
    position: int = 0
    pdo_lost: bool = False
    hb_lost: bool = False
    pdo_reported: bool = False
    hb_reported: bool = False
    error_code: int = 0
    clear_error_on_recovery: bool = False
    cw_slot: tuple[int, int] = (0, 0)
    target_slot: tuple[int, int] = (0, 0)
    sw_slot: tuple[int, int] = (0, 0)
    pos_slot: tuple[int, int] = (0, 0)
    emcy_history: deque[EmcyRecord] = field(
        default_factory=lambda: deque(maxlen=EMCY_HISTORY))
    homing: CanopenDriveHoming | None = None
    """The drive's own homing (mode 6), when an axis homes by the drive."""
    profile: ProfileWriter | None = None
    """0x6081/0x6083/0x6084 kept as the axis asks (a drive in profile position)."""

    @property
    def axis(self) -> Cia402Axis | None:
        return self.sup.axis if self.sup is not None else None

    @property
    def comm_lost(self) -> bool:
        return self.pdo_lost or self.hb_lost or not self.state.active

    @property
    def node_id(self) -> int:
        return self.settings.node_id

    @property
    def label(self) -> str:
        return self.axis.name if self.axis is not None else self.settings.name

    @property
    def counts(self) -> bool:
        """Part of the device's quality and re-arm decisions (optional nodes that are
        absent are not)."""
        return self.settings.mandatory or self.state.active


class CanopenMaster(Driver):
    """CANopen master: CiA 402 drives in CSP with SYNC-synchronous PDOs, and any node.

    Settings: see :data:`runtime.drivers.canopen.settings.MASTER_SCHEMA`. Each drive
    ``D`` of device ``N`` owns the variables ``N.D.<role>`` of
    :class:`runtime.drivers.cia402.roles.DriveRole`; every mapped object of a node
    ``X`` owns ``N.X.<variable>``.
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
        self.config: MasterSettings = parse_settings(settings)
        period_ms = self.config.sync_period_ms
        self._links = []
        for d in self.config.drives:
            roles = (DriveVariables.resolve(image, name, d.name)
                     if d.profile is Profile.CIA402 else None)
            self._links.append(_Link(
                settings=d,
                variables=roles,
                sup=DriveSupervision(
                    f"{name}.{d.name}", roles,
                    enable_timeout_cycles=max(1, round(d.enable_timeout_ms / period_ms)),
                ) if roles is not None else None,
            ))
        for link in self._links:
            if link.sup is not None and link.settings.mode is DriveMode.PP:
                link.profile = ProfileWriter(link.label)
            elif link.sup is not None and link.settings.mode is DriveMode.PV:
                link.profile = ProfileWriter(link.label, PV_OBJECTS, positive=2)
        self._by_node = {link.node_id: link for link in self._links}
        self._by_tpdo: dict[int, tuple[_Link, _RxPdo]] = {}
        self._cond = threading.Condition()
        self._network: canopen.Network | None = None
        self._bootups = BootupWatcher()
        self._heartbeat = HeartbeatConsumer([lk.node_id for lk in self._links],
                                            self.config.heartbeat_consumer_ms)
        self._sync = SyncCounter()
        self._syncs = 0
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
        self._configurers: list[threading.Thread] = []
        self._closing = threading.Event()
        self._channels = [SdoChannel.resolve(image, name, c) for c in self.config.sdo_channels]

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
            self._prepare_pdos(link, link.plan)
        self._connect()
        try:
            self._boot_and_configure()
        except BaseException:
            self.close()
            raise

    def _prepare_pdos(self, link: _Link, plan: DrivePlan) -> None:
        assert link.od is not None
        link.tpdos = [_RxPdo(p, [(b.slot, self.image[b.variable.name], b.bit)
                                 for b in p.bindings], values=[0] * len(p.layout.entries))
                      for p in plan.mapping.tpdos]
        link.rpdos = []
        for p in plan.mapping.rpdos:
            values: list[int | float] = []
            for e in p.layout.entries:
                var = link.od.get_variable(e.index, e.subindex)
                default = var.default if var is not None else 0
                values.append(default if isinstance(default, (int, float)) else 0)
            link.rpdos.append(_TxPdo(p, [(b.slot, self.image[b.variable.name], b.bit)
                                         for b in p.bindings], values))
        if link.axis is not None:
            m = plan.mapping
            link.cw_slot = m.find(PdoDirection.RPDO, *CONTROLWORD)
            link.target_slot = m.find(PdoDirection.RPDO, *TARGET_POSITION)
            link.sw_slot = m.find(PdoDirection.TPDO, *STATUSWORD)
            link.pos_slot = m.find(PdoDirection.TPDO, *POSITION_ACTUAL)

    def _connect(self) -> None:
        cfg = self.config
        try:
            bus = can.Bus(interface=cfg.interface, channel=cfg.channel, bitrate=cfg.bitrate)
        except (can.CanError, OSError, ValueError, ImportError, TypeError) as err:
            raise DriverError(f"{self.name}: cannot open CAN interface {cfg.interface!r} "
                              f"channel {cfg.channel!r}: {err}") from err
        network = canopen.Network(bus)
        network.NOTIFIER_CYCLE = NOTIFIER_POLL_S
        network.NOTIFIER_SHUTDOWN_TIMEOUT = 2.0
        for link in self._links:
            n = link.node_id
            assert link.od is not None and link.plan is not None
            sdo = SdoClient(0x600 + n, 0x580 + n, link.od)  # type: ignore[no-untyped-call]
            sdo.RESPONSE_TIMEOUT = cfg.sdo_timeout_ms / 1000.0
            sdo.MAX_RETRIES = 1
            sdo.network = network
            network.subscribe(0x580 + n, self._on_sdo_response)
            link.sdo = sdo
            network.subscribe(HEARTBEAT_COB_BASE + n, self._on_heartbeat)
            network.subscribe(EMCY_COB_BASE + n, self._on_emcy)
            for rx in link.tpdos:
                self._by_tpdo[rx.cob_id] = (link, rx)
                network.subscribe(rx.cob_id, self._on_tpdo)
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

    def _boot_and_configure(self) -> None:
        cfg = self.config
        nodes = [lk.node_id for lk in self._links]
        command = (NmtCommand.RESET_NODE if cfg.nmt_reset is NmtReset.NODE
                   else NmtCommand.RESET_COMMUNICATION)
        self._bootups.clear(nodes)
        for n in nodes:
            self._send(NMT_COB_ID, nmt_command_data(command, n))
        missing = self._bootups.wait(nodes, cfg.boot_timeout_ms / 1000.0)
        required = sorted(n for n in missing if self._by_node[n].settings.mandatory)
        if required:
            names = ", ".join(f"{self._by_node[n].settings.name} (node {n})" for n in required)
            raise DriverError(f"{self.name}: no boot-up within {cfg.boot_timeout_ms} ms "
                              f"from {names}")
        for n in sorted(missing):
            link = self._by_node[n]
            link.state = NodeState.MISSING
            self.report("node_missing",
                        f"{link.label} (node {n}, optional): no boot-up within "
                        f"{cfg.boot_timeout_ms} ms; configured when it boots", Severity.WARNING)
        started = []
        for link in self._links:
            if link.state is NodeState.WAITING:
                link.state = self._configure(link)
                if link.state is NodeState.CONFIGURING:
                    started.append(link)
        for link in started:
            self._send(NMT_COB_ID, nmt_command_data(NmtCommand.START, link.node_id))
            link.state = NodeState.OPERATIONAL
        self._armed = False
        # One SYNC without RPDOs primes the TPDO values (position_actual), so that the
        # first cycle's target can start from where the drive stands.
        self._send_sync()
        self._tpdos_in(time.monotonic() + cfg.sdo_timeout_ms / 1000.0)
        self.quality = Quality.GOOD

    def _configure(self, link: _Link) -> NodeState:
        """Identity check then SDO configuration; CONFIGURING when ready to start.

        Raises
        ------
        DriverError
            When a mandatory node's configuration fails (an optional one is reported).
        """
        assert link.sdo is not None and link.plan is not None and link.od is not None
        try:
            with self._sdo_transfer(link):
                wrong = identity_mismatches(link.sdo, link.node_id,
                                            expected_identity(link.od, link.settings))
                if not wrong:
                    apply_writes(link.sdo, link.node_id, link.plan.writes)
        except DriverError as err:
            if link.settings.mandatory:
                raise
            self.report("node_config_failed", f"{link.label} (node {link.node_id}, "
                        f"optional): {err}", Severity.WARNING)
            return NodeState.FAILED
        if wrong:
            self.report("wrong_device", f"{link.label} (node {link.node_id}): wrong device: "
                        + "; ".join(wrong) + "; left unconfigured")
            return NodeState.WRONG_DEVICE
        return NodeState.CONFIGURING

    @contextmanager
    def _sdo_transfer(self, link: _Link) -> Iterator[None]:
        """SDO responses are taken only inside this block: stale ones are dropped first,
        and any that arrive outside a transfer are counted and dropped."""
        assert link.sdo is not None
        with link.sdo_lock:
            with self._cond:
                link.sdo_active = True
            while not link.sdo.responses.empty():
                link.sdo.responses.get_nowait()
                link.malformed.count(FrameProblem.SDO_UNSOLICITED)
            try:
                yield
            finally:
                with self._cond:
                    link.sdo_active = False

    def _configure_late(self, link: _Link) -> None:
        """Helper thread: an optional node booted after open; configure and start it."""
        try:
            state = self._configure(link)
        except DriverError as err:  # not raised for optional nodes, kept for safety
            self.report("node_config_failed", f"{link.label}: {err}", Severity.WARNING)
            state = NodeState.FAILED
        if state is NodeState.CONFIGURING and not self._closing.is_set():
            self._send(NMT_COB_ID, nmt_command_data(NmtCommand.START, link.node_id))
            state = NodeState.OPERATIONAL
        with self._cond:
            link.ready = state

    def close(self) -> None:
        """Quick-stop drives still enabled, stop the receiver, shut the bus (idempotent)."""
        network = self._network
        if network is None:
            return
        self._closing.set()
        for t in self._configurers:
            t.join(timeout=5.0)
        self._configurers = []
        for ch in self._channels:
            if ch.thread is not None:
                ch.thread.join(timeout=5.0)
                ch.thread = None
        if any(lk.sup is not None and lk.sup.axis.operation_enabled and not lk.sup.quick_stop
               for lk in self._links):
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

    # ------------------------------------------------------------------ receive thread

    def _on_tpdo(self, can_id: int, data: bytearray, timestamp: float) -> None:
        owner = self._by_tpdo.get(can_id)
        if owner is None:
            return
        link, rx = owner
        if len(data) < rx.plan.layout.size_bytes:
            link.malformed.count(FrameProblem.PDO_LENGTH)
            return
        with self._cond:
            rx.rx_count += 1
            rx.rx_data = bytes(data)
            self._cond.notify_all()

    def _on_sdo_response(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._by_node.get(can_id - 0x580)
        if link is None or link.sdo is None:
            return
        with self._cond:
            active = link.sdo_active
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
        self._bootups.on_heartbeat(node_id, state)
        self._heartbeat.on_heartbeat(node_id, state)

    def _on_emcy(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._by_node.get(can_id - EMCY_COB_BASE)
        if link is None:
            return
        msg = decode_emcy(can_id - EMCY_COB_BASE, data)
        if msg is None:
            link.malformed.count(FrameProblem.EMCY_TOO_SHORT)
            return
        with self._cond:
            if len(link.emcy) < EMCY_QUEUE:
                link.emcy.append(msg)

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
        for ch in self._channels:
            if ch.thread is not None:
                ch.thread.join(max(0.0, deadline - time.monotonic()))
        for link in self._links:
            if link.homing is not None:
                link.homing.join(deadline - time.monotonic())
            if link.profile is not None:
                link.profile.join(deadline - time.monotonic())
        if self._tpdos_in(deadline):
            return True
        self.stats.timeouts += 1
        return False

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for the TPDOs answering the last SYNC."""
        return self._tpdos_in(time.monotonic() + max(0.0, timeout_s))

    def _tpdos_in(self, deadline: float) -> bool:
        """Wait until every node still communicating answered the last SYNC, or the
        ``time.monotonic()`` deadline; False when some TPDO is still missing."""
        with self._cond:
            while True:
                pending = [rx for lk in self._links if not lk.comm_lost for rx in lk.tpdos
                           if rx.plan.awaited and rx.rx_count - rx.owed_base < self._syncs]
                if not pending:
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)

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
        with self._cond:
            snapshot = []
            for link in self._links:
                frames = [(rx, rx.rx_count, rx.rx_data) for rx in link.tpdos]
                snapshot.append((link, frames, link.emcy, link.ready))
                link.emcy = []
                link.ready = None
                for rx in link.tpdos:
                    rx.owed_base = rx.rx_count - self._syncs
        for link, _, _, ready in snapshot:
            if ready is not None:
                self._node_ready(link, ready)  # restarts its heartbeat clock: before lost()
        lost_nodes = set(self._heartbeat.lost(self._supervision_s))
        owed = self._answers_awaited or (
            self.answer_clock() - self._sync_sent_s
            >= TPDO_ANSWER_SHARE * self.config.sync_period_ms / 1000.0)
        worst = Quality.GOOD
        for link, frames, emcys, _ in snapshot:
            self._supervise_states(link)
            quality = self._latch(link, frames, owed)
            self._supervise_heartbeat(link, link.node_id in lost_nodes and link.state.active)
            for msg in emcys:
                self._handle_emcy(link, msg)
            self._supervise_frames(link)
            if link.comm_lost:
                quality = Quality.BAD
            if link.counts:
                worst = max(worst, quality)
            self._publish_inputs(link, now_s)
        for ch in self._channels:
            ch.publish(now_s)
        self.quality = worst if self._network is not None else Quality.BAD
        self.stats.reads += 1
        self.cycle += 1

    def _node_ready(self, link: _Link, state: NodeState) -> None:
        link.state = state
        if state.active:
            for rx in link.tpdos:
                rx.owed_base = rx.rx_count
                rx.last_read = rx.rx_count
            link.missed = 0
            self._heartbeat.restart(link.node_id, self._supervision_s)
            self.report("node_configured", f"{link.label} (node {link.node_id}): booted "
                        "late, configured and started", Severity.INFO)

    def _supervise_states(self, link: _Link) -> None:
        """Start configuring an optional node whose boot-up arrived after open."""
        if link.state is not NodeState.MISSING or self._closing.is_set():
            return
        if not self._bootups.booted(link.node_id):
            return
        link.state = NodeState.CONFIGURING
        t = threading.Thread(target=self._configure_late, args=(link,),
                             name=f"canopen-configure-{link.node_id}", daemon=True)
        self._configurers = [c for c in self._configurers if c.is_alive()] + [t]
        t.start()

    def _latch(self, link: _Link, frames: list[tuple[_RxPdo, int, bytes]],
               owed: bool) -> Quality:
        """Latch a node's TPDOs; a missing one counts as missed only when ``owed`` (the
        node has had time to answer the last SYNC, see :data:`TPDO_ANSWER_SHARE`)."""
        if not link.state.active:
            return Quality.BAD
        awaited = False
        fresh_all = True
        for rx, rx_count, data in frames:
            rx.fresh = False
            if rx_count > rx.last_read:
                rx.last_read = rx_count
                rx.values = rx.plan.layout.unpack(data)
                rx.fresh = True
            if rx.plan.awaited:
                awaited = True
                fresh_all = fresh_all and rx.fresh
        if link.axis is not None:
            k, slot = link.sw_slot
            link.statusword = int(link.tpdos[k].values[slot]) & 0xFFFF \
                if link.tpdos[k].last_read else None
            k, slot = link.pos_slot
            link.position = int(link.tpdos[k].values[slot])
        if not awaited or fresh_all:
            link.missed = 0
            if link.pdo_lost:
                link.pdo_lost = False
                self.report("pdo_restored", f"{link.label}: TPDOs arrive again", Severity.INFO)
            return Quality.GOOD
        if not owed:
            return Quality.BAD if link.pdo_lost else Quality.STALE
        link.missed += 1
        if link.missed >= self.config.tpdo_timeout_cycles:
            link.pdo_lost = True
            if not link.pdo_reported:
                link.pdo_reported = True
                cobs = ", ".join(f"0x{rx.cob_id:03X}" for rx in link.tpdos
                                 if rx.plan.awaited and not rx.fresh)
                self.report("pdo_timeout",
                            f"{link.label} (node {link.node_id}): no TPDO {cobs} for "
                            f"{link.missed} SYNC cycles")
            return Quality.BAD
        return Quality.STALE

    def _supervise_heartbeat(self, link: _Link, lost: bool) -> None:
        link.hb_lost = lost
        if lost and not link.hb_reported:
            link.hb_reported = True
            self.report("heartbeat_lost",
                        f"{link.label} (node {link.node_id}): no heartbeat for more "
                        f"than {self.config.heartbeat_consumer_ms} ms")

    def _supervise_frames(self, link: _Link) -> None:
        m = link.malformed
        total = m.total
        if total == m.seen_total:
            return
        self.stats.errors += total - m.seen_total
        m.seen_total = total
        if not m.warned:
            m.warned = True
            self.report("malformed_frames",
                        f"{link.label} (node {link.node_id}): malformed or unexpected CAN "
                        f"frames dropped: {m.as_dict()} (counted in the status)",
                        Severity.WARNING)

    def _handle_emcy(self, link: _Link, msg: EmcyMessage) -> None:
        link.emcy_history.append(EmcyRecord(self.now_s, msg))
        if msg.is_reset:
            link.error_code = 0
            self.report("EMCY 0x0000", f"{link.label}: {msg.describe()}", Severity.INFO)
            return
        link.error_code = msg.error_code
        owner = link.sup.owner if link.sup is not None else None
        if owner is None:
            self.report(f"EMCY 0x{msg.error_code:04X}", f"{link.label}: {msg.describe()}")
        else:
            # A drive that faults on it goes to Fault: its axis's ErrorStop.
            self.report(f"EMCY 0x{msg.error_code:04X}", f"{link.label}: {msg.describe()} "
                        f"(drive of axis {owner})", Severity.WARNING)

    def _publish_inputs(self, link: _Link, now_s: float) -> None:
        lost = link.comm_lost
        for rx in link.tpdos:
            if not rx.variables:
                continue
            if lost or rx.last_read == 0:
                quality = Quality.BAD
            elif rx.plan.awaited and not rx.fresh:
                quality = Quality.STALE
            else:
                quality = Quality.GOOD
            for slot, var, bit in rx.variables:
                value = rx.values[slot]
                var.set(value if bit is None else bool(int(value) >> bit & 1), quality, now_s)
        if link.variables is not None:
            self._publish_drive(link, link.variables, now_s)

    def _publish_drive(self, link: _Link, v: DriveVariables, now_s: float) -> None:
        assert link.axis is not None
        quality = Quality.BAD if link.comm_lost else (
            Quality.GOOD if link.missed == 0 else Quality.STALE)
        if link.statusword is None:
            quality = Quality.BAD
        sw = link.statusword or 0
        state = decode_state(sw) if link.statusword is not None else None
        faulted = state in (Cia402State.FAULT, Cia402State.FAULT_REACTION_ACTIVE)
        if link.clear_error_on_recovery and link.statusword is not None and not faulted:
            link.clear_error_on_recovery = False
            link.error_code = 0
        v.position_actual.set(link.position, quality, now_s)
        if not link.axis.operation_enabled or link.comm_lost:
            # Follow-up: while the drive is not enabled the target output tracks the
            # actual position, so enabling never makes the drive jump to a stale target.
            v.target_position.set(link.position, Quality.GOOD, now_s)
        v.statusword.set(sw, quality, now_s)
        v.state.set(state_code(state), quality, now_s)
        v.operation_enabled.set(state is Cia402State.OPERATION_ENABLED and not link.comm_lost,
                                quality, now_s)
        assert link.sup is not None
        v.fault.set(bool(faulted or link.comm_lost or link.sup.axis_fault), Quality.GOOD, now_s)
        v.error_code.set(link.error_code, Quality.GOOD, now_s)
        status = link.homing.status if link.homing is not None else HomingStatus.IDLE
        v.homing_status.set(int(status), Quality.GOOD, now_s)
        ready = link.profile is not None and link.profile.ready(
            _profile_of(v, link.settings.mode))
        v.profile_ready.set(ready, Quality.GOOD, now_s)

    def write_outputs(self, now_s: float) -> None:
        """One controlword per drive from its axis, the RPDOs, the master heartbeat,
        then the SYNC."""
        self.now_s = now_s
        self._heartbeat.set_clock(self._supervision_s)
        if self._network is None:
            return
        ok = True
        for link in self._links:
            word = self._step_axis(link)
            if link.state.active:
                ok = self._send_rpdos(link, word, self._target_for(link)) and ok
        self._produce_heartbeat()
        self._serve_sdo_channels()
        ok = self._send_sync() and ok
        if ok:
            self.stats.writes += 1
        self.stats.last_exchange_ms = (time.perf_counter() - self._read_started_s) * 1000.0

    def _step_axis(self, link: _Link) -> int:
        if link.sup is None:
            return 0
        fresh = link.missed == 0 and not link.comm_lost
        homing = link.homing
        if homing is not None:
            # In homing mode statusword bit 13 is a homing error, not a following error.
            link.sup.axis.csp = not homing.active
        statusword = link.statusword if fresh else None
        word = link.sup.step(statusword, comm_lost=link.comm_lost)
        self._report_axis_events(link)
        if link.profile is not None and link.variables is not None:
            link.profile.step(_profile_of(link.variables, link.settings.mode),
                              link.sdo, link.od,
                              lambda: self._sdo_transfer(link))
        if homing is not None and link.variables is not None:
            before = homing.status
            bits = homing.step(bool(link.variables.homing_start.value), statusword,
                               link.sup.axis.operation_enabled and not link.comm_lost,
                               link.sdo, link.od, lambda: self._sdo_transfer(link))
            if word == controlword(Command.ENABLE_OPERATION):
                word |= bits
            if homing.status is HomingStatus.ERROR and before is not HomingStatus.ERROR:
                detail = f": {homing.message}" if homing.message else ""
                self.report("drive_homing_error", f"{link.label}: the drive's homing "
                            f"(method {homing.sequencer.setup.method}) failed{detail}",
                            Severity.WARNING)
        return word

    def _produce_heartbeat(self) -> None:
        period_ms = self.config.heartbeat_producer_ms
        if period_ms <= 0:
            return
        if self._supervision_s + 1e-9 >= self._next_heartbeat_s:
            self._next_heartbeat_s = self._supervision_s + period_ms / 1000.0
            self._send(HEARTBEAT_COB_BASE + self.config.master_node_id,
                       bytes((NmtState.OPERATIONAL.value,)))

    def _target_for(self, link: _Link) -> int:
        return link.sup.target(link.position) if link.sup is not None else 0

    def _report_axis_events(self, link: _Link) -> None:
        assert link.sup is not None
        for event in link.sup.take_events():
            self.report(event.kind.value, event.message, event.severity)

    def _send_rpdos(self, link: _Link, word: int, target: int) -> bool:
        for tx in link.rpdos:
            for slot, var, bit in tx.variables:
                if bit is None:
                    tx.values[slot] = var.value
                elif var.value:
                    tx.values[slot] = int(tx.values[slot]) | (1 << bit)
                else:
                    tx.values[slot] = int(tx.values[slot]) & ~(1 << bit)
        if link.axis is not None:
            k, slot = link.cw_slot
            link.rpdos[k].values[slot] = word
            k, slot = link.target_slot
            link.rpdos[k].values[slot] = target
        ok = True
        for tx in link.rpdos:
            ok = self._send(tx.plan.layout.cob_id, tx.plan.layout.pack(tx.values)) and ok
        return ok

    def _send_sync(self) -> bool:
        with self._cond:
            self._syncs += 1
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
        for link in self._links:
            if link.sup is not None:
                link.sup.enter_safe_state()
        if self._network is None:
            return
        for link in self._links:
            if not link.state.active:
                continue
            word = self._step_axis(link)
            self._send_rpdos(link, word, link.position)
        self._send_sync()

    def safe_state_reached(self) -> bool:
        """Every drive de-energized, or out of reach (then nothing more can be sent);
        nodes without a CiA 402 axis (I/O modules) have no stop to wait for."""
        return all(link.axis is None or link.comm_lost or not link.state.active
                   or link.axis.de_energized for link in self._links)

    def hand_drive_faults_to_axis(self, drive: str, axis: str) -> None:
        """The drive's own faults (its Fault state, statusword bit 13, its EMCY) are
        the ErrorStop of PLCopen axis ``axis``: reported as WARNINGs."""
        link = next((k for k in self._links
                     if k.settings.name == drive and k.sup is not None), None)
        if link is None or link.sup is None:
            raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")
        link.sup.hand_faults_to_axis(axis)

    def configure_drive_homing(self, drive: str, setup: HomingSetup) -> None:
        """Drive ``drive`` homes by itself (mode 6) with ``setup`` while its
        ``homing_start`` is TRUE (see :mod:`runtime.drivers.cia402.homing`)."""
        link = next((k for k in self._links
                     if k.settings.name == drive and k.sup is not None), None)
        if link is None:
            raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")
        link.homing = CanopenDriveHoming(link.label, setup, link.settings.mode.value)

    def acknowledge(self) -> None:
        """Operator acknowledge: fault reset (bit 7 edge) and re-arm fault reporting."""
        self._bus_error_reported = False
        for link in self._links:
            if link.sup is not None:
                link.sup.acknowledge()
            # Conditions still present after the acknowledge are reported again.
            link.pdo_reported = False
            link.hb_reported = False
            link.clear_error_on_recovery = True
            link.malformed.warned = False  # frames after the acknowledge warn again

    # ------------------------------------------------------------------ acyclic SDO

    def _serve_sdo_channels(self) -> None:
        if self._closing.is_set():
            return
        for ch in self._channels:
            request = ch.take_request()
            if request is None:
                continue
            ch.thread = threading.Thread(target=self._sdo_request, args=(ch, *request),
                                         name=f"canopen-sdo-{ch.name}", daemon=True)
            ch.thread.start()

    def _sdo_request(self, ch: SdoChannel, request: int, node_id: int, index: int,
                     subindex: int, write: bool, value: int) -> None:
        """Helper thread: one program SDO transfer; the answer carries the abort code."""
        link = self._by_node.get(node_id)
        if link is None or link.sdo is None or link.od is None or not link.state.active:
            ch.finish(SdoAnswer(request, ABORT_GENERAL))
            return
        var = find_variable(link.od, index, subindex)
        try:
            with self._sdo_transfer(link):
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

    def sdo_download(self, node_id: int, index: int, subindex: int, data: bytes) -> None:
        """Write one object of a node by SDO; blocks up to ``sdo_timeout_ms``.

        Between cycles only (a tool, a test), as :meth:`sdo_upload`.

        Raises
        ------
        DriverError
            Unknown node, closed master, SDO abort (with its CiA 301 code) or timeout.
        """
        link = self._by_node.get(node_id)
        if link is None or link.sdo is None or self._network is None:
            raise DriverError(f"{self.name}: no open node {node_id}")
        try:
            with self._sdo_transfer(link):
                link.sdo.download(index, subindex, data)
        except (SdoAbortedError, SdoCommunicationError) as err:
            raise DriverError(f"{link.label} (node {node_id}): writing "
                              f"0x{index:04X}sub{subindex}: {err}") from err

    def sdo_upload(self, node_id: int, index: int, subindex: int = 0) -> bytes:
        """Read one object of a node by SDO; blocks up to ``sdo_timeout_ms``.

        Between cycles only (a tool, a test, a driver-side request queue): never
        from a function block.

        Raises
        ------
        DriverError
            Unknown node, closed master, SDO abort (with its CiA 301 code) or timeout.
        """
        link = self._by_node.get(node_id)
        if link is None or link.sdo is None or self._network is None:
            raise DriverError(f"{self.name}: no open node {node_id}")
        try:
            with self._sdo_transfer(link):
                return bytes(link.sdo.upload(index, subindex))
        except (SdoAbortedError, SdoCommunicationError) as err:
            raise DriverError(f"{link.label} (node {node_id}): reading "
                              f"0x{index:04X}sub{subindex}: {err}") from err

    # ------------------------------------------------------------------ status

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters and the state of every node."""
        out = super().status()
        drives: dict[str, Any] = {}
        nodes: dict[str, Any] = {}
        for link in self._links:
            entry: dict[str, Any] = {
                "node_id": link.node_id,
                "profile": link.settings.profile.name.lower(),
                "node_state": link.state.value,
                "heartbeat_lost": link.hb_lost,
                "pdo_lost": link.pdo_lost,
                "malformed_frames": link.malformed.as_dict(),
                "emcy_history": [r.as_dict() for r in link.emcy_history],
            }
            if link.axis is not None:
                state = link.axis.state
                entry.update({
                    "state": state.name if state is not None else "UNKNOWN",
                    "statusword": link.statusword,
                    "position_actual": link.position,
                    "error_code": link.error_code,
                })
                drives[link.settings.name] = entry
            else:
                nodes[link.settings.name] = entry
        out["drives"] = drives
        out["nodes"] = nodes
        out["sdo_channels"] = {ch.name: {"served": ch.served, "failed": ch.failed}
                               for ch in self._channels}
        out["safe_state"] = any(lk.sup is not None and (lk.sup.quick_stop or lk.sup.inhibited)
                                for lk in self._links)
        return out


def _profile_of(v: DriveVariables, mode: DriveMode) -> tuple[int, int, int]:
    """What the axis asks of its drive's profile objects, counts: (0x6081, 0x6083,
    0x6084) in profile position, (0x6083, 0x6084, 0x60FF) in profile velocity."""
    ramps = (int(v.profile_acceleration.value or 0), int(v.profile_deceleration.value or 0))
    if mode is DriveMode.PV:
        return (*ramps, int(v.target_velocity.value or 0))
    return (int(v.profile_velocity.value or 0), *ramps)
