"""CANopen master for CiA 402 drives in cyclic synchronous position mode.

One cycle, as the PLC drives it::

    await_inputs(timeout_s)   # virtual clock only: the TPDOs owed for the last SYNC
    read_inputs(now_s)        # latch statusword / position, supervise, report faults
    ... function blocks ...
    write_outputs(now_s)      # one controlword per drive (Cia402Axis), RPDOs, SYNC

The cyclic exchange is done on raw frames: bus listener callbacks (canopen's notifier
thread) only store data under a lock, and the cycle methods never wait except in
``await_inputs``, bounded by its timeout.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import can
import canopen
from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.client import SdoClient

from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.canopen.emcy import EMCY_COB_BASE, EmcyMessage, decode_emcy
from runtime.drivers.canopen.heartbeat import HeartbeatConsumer
from runtime.drivers.canopen.nmt import (
    HEARTBEAT_COB_BASE,
    NMT_COB_ID,
    BootupWatcher,
    NmtCommand,
    decode_heartbeat,
    nmt_command_data,
)
from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.drivers.canopen.open_checks import open_issues
from runtime.drivers.canopen.sdo_configuration import (
    CONTROLWORD,
    POSITION_ACTUAL,
    STATUSWORD,
    TARGET_POSITION,
    DrivePlan,
    apply_writes,
    check_device_type,
    plan_drive,
)
from runtime.drivers.canopen.settings import (
    MASTER_SCHEMA,
    DriveSettings,
    MasterSettings,
    NmtReset,
    parse_settings,
)
from runtime.drivers.canopen.sync import SyncCounter
from runtime.drivers.cia402.axis import Cia402Axis
from runtime.drivers.cia402.roles import DriveVariables, declare_drive_variables
from runtime.drivers.cia402.state import Cia402State, decode_state, state_code
from runtime.errors import DriverError
from runtime.faults import Severity
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record

NOTIFIER_POLL_S = 0.05
"""Receive-thread poll period: bounds how long ``close`` waits for the thread."""


@dataclass
class _Link:
    """Everything the master keeps about one drive."""

    settings: DriveSettings
    variables: DriveVariables
    axis: Cia402Axis
    od: ObjectDictionary | None = None
    plan: DrivePlan | None = None
    sdo: SdoClient | None = None
    # Written by the receive thread (under the master's lock).
    rx_count: int = 0
    rx_data: bytes = b""
    emcy: list[EmcyMessage] = field(default_factory=list)
    # Cycle-thread state.
    owed_base: int = 0
    last_rx_read: int = 0
    missed: int = 0
    statusword: int | None = None
    position: int = 0
    pdo_lost: bool = False
    hb_lost: bool = False
    pdo_reported: bool = False
    hb_reported: bool = False
    axis_fault: bool = False
    error_code: int = 0
    clear_error_on_recovery: bool = False
    ack_request: bool = False
    rpdo_values: list[int] = field(default_factory=list)
    cw_slot: int = 0
    target_slot: int = 0
    sw_slot: int = 0
    pos_slot: int = 0
    tpdo_values: list[int] = field(default_factory=list)

    @property
    def comm_lost(self) -> bool:
        return self.pdo_lost or self.hb_lost

    @property
    def node_id(self) -> int:
        return self.settings.node_id


class CanopenMaster(Driver):
    """CANopen master driving CiA 402 drives in CSP with SYNC-synchronous PDOs.

    Settings: see :data:`runtime.drivers.canopen.settings.MASTER_SCHEMA`. Each drive
    ``D`` of device ``N`` owns the variables ``N.D.<role>`` of
    :class:`runtime.drivers.cia402.roles.DriveRole`.
    """

    kind: ClassVar[str] = "canopen"
    settings_schema: ClassVar[Record] = MASTER_SCHEMA

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> list[tuple[str, str]]:
        """The interface looked up, each drive's EDS read and its configuration planned,
        as ``open`` does."""
        return open_issues(settings)

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """The CiA 402 role variables of every drive under ``settings['drives']``."""
        out: list[Variable] = []
        for drive in (settings.get("drives") or {}):
            out += declare_drive_variables(name, str(drive))
        return out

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
        self._links = [
            _Link(
                settings=d,
                variables=DriveVariables.resolve(image, name, d.name),
                axis=Cia402Axis(
                    f"{name}.{d.name}",
                    enable_timeout_cycles=max(1, round(d.enable_timeout_ms / period_ms)),
                ),
            )
            for d in self.config.drives
        ]
        self._by_node = {link.node_id: link for link in self._links}
        self._cond = threading.Condition()
        self._network: canopen.Network | None = None
        self._bootups = BootupWatcher()
        self._heartbeat = HeartbeatConsumer([lk.node_id for lk in self._links],
                                            self.config.heartbeat_consumer_ms)
        self._sync = SyncCounter()
        self._syncs = 0
        self._armed = False
        self._supervision_s = 0.0
        self._safe = False
        self._bus_error_reported = False
        self._read_started_s = 0.0

    # ------------------------------------------------------------------ open / close

    def open(self) -> None:
        """Connect, reset and boot the drives, configure them by SDO, start them.

        Bounded by ``boot_timeout_ms`` for the boot-ups and ``sdo_timeout_ms`` per SDO
        transfer.

        Raises
        ------
        DriverError
            On an EDS problem (node, index, subindex named), a bus that cannot be
            opened, a drive that does not boot, or a refused configuration write.
        """
        if self._network is not None:
            raise DriverError(f"{self.name}: already open")
        for link in self._links:
            link.od = load_eds(link.settings.eds, link.node_id)
            link.plan = plan_drive(link.od, link.settings, self.config)
            self._prepare_slots(link, link.plan)
        self._connect()
        try:
            self._boot_and_configure()
        except BaseException:
            self.close()
            raise

    def _prepare_slots(self, link: _Link, plan: DrivePlan) -> None:
        rpdo, tpdo = plan.rpdo, plan.tpdo
        link.cw_slot = rpdo.position(*CONTROLWORD) or 0
        link.target_slot = rpdo.position(*TARGET_POSITION) or 0
        link.sw_slot = tpdo.position(*STATUSWORD) or 0
        link.pos_slot = tpdo.position(*POSITION_ACTUAL) or 0
        assert link.od is not None
        values = []
        for e in rpdo.entries:
            var = link.od.get_variable(e.index, e.subindex)
            default = var.default if var is not None else 0
            values.append(int(default) if isinstance(default, (int, float)) else 0)
        link.rpdo_values = values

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
            network.subscribe(0x580 + n, sdo.on_response)
            link.sdo = sdo
            network.subscribe(HEARTBEAT_COB_BASE + n, self._on_heartbeat)
            network.subscribe(EMCY_COB_BASE + n, self._on_emcy)
            network.subscribe(link.plan.tpdo.cob_id, self._on_tpdo)
        self._network = network
        try:
            network.connect()
        except (can.CanError, OSError) as err:
            raise DriverError(f"{self.name}: cannot start the CAN receiver: {err}") from err

    def _boot_and_configure(self) -> None:
        cfg = self.config
        nodes = [lk.node_id for lk in self._links]
        command = (NmtCommand.RESET_NODE if cfg.nmt_reset is NmtReset.NODE
                   else NmtCommand.RESET_COMMUNICATION)
        self._bootups.clear(nodes)
        for n in nodes:
            self._send(NMT_COB_ID, nmt_command_data(command, n))
        missing = self._bootups.wait(nodes, cfg.boot_timeout_ms / 1000.0)
        if missing:
            names = ", ".join(f"{self._by_node[n].settings.name} (node {n})"
                              for n in sorted(missing))
            raise DriverError(f"{self.name}: no boot-up within {cfg.boot_timeout_ms} ms "
                              f"from {names}")
        for link in self._links:
            assert link.sdo is not None and link.plan is not None
            check_device_type(link.sdo, link.node_id)
            apply_writes(link.sdo, link.node_id, link.plan.writes)
        for n in nodes:
            self._send(NMT_COB_ID, nmt_command_data(NmtCommand.START, n))
        self._safe = False
        self._armed = False
        # One SYNC without RPDOs primes position_actual, so that the first cycle's
        # target can start from where the drive stands.
        self._send_sync()
        self.await_inputs(cfg.sdo_timeout_ms / 1000.0)
        self.quality = Quality.GOOD

    def close(self) -> None:
        """Quick-stop drives still enabled, stop the receiver, shut the bus (idempotent)."""
        network = self._network
        if network is None:
            return
        if not self._safe and any(lk.axis.operation_enabled for lk in self._links):
            self.enter_safe_state()
        self._network = None
        try:
            network.disconnect()
        except Exception as err:  # a failing notifier or bus must not stop the shutdown
            self.stats.errors += 1
            self.report("close_error", f"{self.name}: closing the CAN bus: {err}",
                        Severity.WARNING)
        self.quality = Quality.BAD

    # ------------------------------------------------------------------ receive thread

    def _on_tpdo(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._tpdo_owner(can_id)
        if link is None:
            return
        with self._cond:
            link.rx_count += 1
            link.rx_data = bytes(data)
            self._cond.notify_all()

    def _tpdo_owner(self, can_id: int) -> _Link | None:
        for link in self._links:
            if link.plan is not None and link.plan.tpdo.cob_id == can_id:
                return link
        return None

    def _on_heartbeat(self, can_id: int, data: bytearray, timestamp: float) -> None:
        node_id = can_id - HEARTBEAT_COB_BASE
        state = decode_heartbeat(data)
        self._bootups.on_heartbeat(node_id, state)
        self._heartbeat.on_heartbeat(node_id, state)

    def _on_emcy(self, can_id: int, data: bytearray, timestamp: float) -> None:
        link = self._by_node.get(can_id - EMCY_COB_BASE)
        msg = decode_emcy(can_id - EMCY_COB_BASE, data)
        if link is None or msg is None:
            return
        with self._cond:
            if len(link.emcy) < 64:  # bounded: a babbling drive must not eat memory
                link.emcy.append(msg)

    # ------------------------------------------------------------------ cycle

    def await_inputs(self, timeout_s: float) -> bool:
        """Wait (bounded) until every drive still communicating answered the last SYNC.

        Returns
        -------
        bool
            False when some TPDO did not arrive within ``timeout_s`` of real time.
        """
        deadline = time.monotonic() + max(0.0, timeout_s)
        with self._cond:
            while True:
                pending = [lk for lk in self._links
                           if not lk.comm_lost and lk.rx_count - lk.owed_base < self._syncs]
                if not pending:
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    self.stats.timeouts += 1
                    return False
                self._cond.wait(left)

    def read_inputs(self, now_s: float) -> None:
        """Latch the TPDOs received since the last SYNC and supervise every drive."""
        self._read_started_s = time.perf_counter()
        self.now_s = now_s
        # Heartbeats are supervised on the time of the cycles that ran: a stall of the
        # PLC's own host (cycles skipped) must not count against a drive, whose frames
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
                snapshot.append((link, link.rx_count, link.rx_data, link.emcy))
                link.emcy = []
                link.owed_base = link.rx_count - self._syncs
        lost_nodes = set(self._heartbeat.lost(self._supervision_s))
        worst = Quality.GOOD
        for link, rx_count, data, emcys in snapshot:
            worst = max(worst, self._latch(link, rx_count, data, now_s))
            self._supervise_heartbeat(link, link.node_id in lost_nodes)
            for msg in emcys:
                self._handle_emcy(link, msg)
            if link.comm_lost:
                worst = Quality.BAD
            self._publish_inputs(link, now_s)
        self.quality = worst if self._network is not None else Quality.BAD
        self.stats.reads += 1
        self.cycle += 1

    def _latch(self, link: _Link, rx_count: int, data: bytes, now_s: float) -> Quality:
        assert link.plan is not None
        if rx_count > link.last_rx_read:
            link.last_rx_read = rx_count
            try:
                values = link.plan.tpdo.unpack(data)
            except ValueError as err:
                self.stats.errors += 1
                self.report("pdo_length", f"{link.axis.name}: {err}", Severity.WARNING)
            else:
                link.tpdo_values = values
                link.statusword = values[link.sw_slot] & 0xFFFF
                link.position = values[link.pos_slot]
                link.missed = 0
                if link.pdo_lost:
                    link.pdo_lost = False
                    self.report("pdo_restored", f"{link.axis.name}: TPDOs arrive again",
                                Severity.INFO)
                return Quality.GOOD
        link.missed += 1
        if link.missed >= self.config.tpdo_timeout_cycles:
            link.pdo_lost = True
            if not link.pdo_reported:
                link.pdo_reported = True
                self.report("pdo_timeout",
                            f"{link.axis.name} (node {link.node_id}): no TPDO "
                            f"0x{link.plan.tpdo.cob_id:03X} for {link.missed} SYNC cycles")
            return Quality.BAD
        return Quality.STALE

    def _supervise_heartbeat(self, link: _Link, lost: bool) -> None:
        link.hb_lost = lost
        if lost and not link.hb_reported:
            link.hb_reported = True
            self.report("heartbeat_lost",
                        f"{link.axis.name} (node {link.node_id}): no heartbeat for more "
                        f"than {self.config.heartbeat_consumer_ms} ms")

    def _handle_emcy(self, link: _Link, msg: EmcyMessage) -> None:
        if msg.is_reset:
            link.error_code = 0
            self.report("EMCY 0x0000", f"{link.axis.name}: {msg.describe()}", Severity.INFO)
            return
        link.error_code = msg.error_code
        self.report(f"EMCY 0x{msg.error_code:04X}", f"{link.axis.name}: {msg.describe()}")

    def _publish_inputs(self, link: _Link, now_s: float) -> None:
        v = link.variables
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
        v.fault.set(bool(faulted or link.comm_lost or link.axis_fault), Quality.GOOD, now_s)
        v.error_code.set(link.error_code, Quality.GOOD, now_s)

    def write_outputs(self, now_s: float) -> None:
        """One controlword per drive from its axis, the RPDOs, then the SYNC."""
        self.now_s = now_s
        self._heartbeat.set_clock(self._supervision_s)
        if self._network is None:
            return
        if self._safe and self._may_rearm():
            # Released like the Modbus drives: once every enable request is down and no
            # drive is faulted or lost, a later rising enable may enable again (an
            # operator STOP, then START). Faults still need the acknowledge.
            self._safe = False
        ok = True
        for link in self._links:
            fresh = link.missed == 0 and not link.comm_lost
            word = link.axis.step(
                link.statusword if fresh else None,
                enable=bool(link.variables.enable.value) and not self._safe,
                quick_stop=self._safe or link.comm_lost,
                acknowledge=link.ack_request,
            )
            link.ack_request = False
            self._report_axis_events(link)
            ok = self._send_rpdo(link, word, self._target_for(link)) and ok
        ok = self._send_sync() and ok
        if ok:
            self.stats.writes += 1
        self.stats.last_exchange_ms = (time.perf_counter() - self._read_started_s) * 1000.0

    def _may_rearm(self) -> bool:
        return all(not link.variables.enable.value and not link.axis_fault
                   and not link.comm_lost and not link.axis.faulted for link in self._links)

    def _target_for(self, link: _Link) -> int:
        # Until the drive reports OPERATION_ENABLED the target tracks the actual position,
        # so that enabling never makes the drive jump.
        if link.axis.operation_enabled and not self._safe:
            return int(link.variables.target_position.value)
        return link.position

    def _report_axis_events(self, link: _Link) -> None:
        for event in link.axis.take_events():
            if event.severity >= Severity.ERROR:
                link.axis_fault = True
            self.report(event.kind.value, event.message, event.severity)

    def _send_rpdo(self, link: _Link, word: int, target: int) -> bool:
        assert link.plan is not None
        values = link.rpdo_values
        values[link.cw_slot] = word
        values[link.target_slot] = target
        return self._send(link.plan.rpdo.cob_id, link.plan.rpdo.pack(values))

    def _send_sync(self) -> bool:
        with self._cond:
            self._syncs += 1
        return self._send(self.config.sync_cob_id, self._sync.next_data())

    def _send(self, cob_id: int, data: bytes) -> bool:
        network = self._network
        if network is None:
            return False
        try:
            network.send_message(cob_id, data)
        except (can.CanError, OSError) as err:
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
        immediately, so that the drives react even when no further cycle runs.
        Latched until :meth:`acknowledge`, the next :meth:`open`, or a cycle in which
        every enable request is down and no drive is faulted or lost.
        """
        self._safe = True
        if self._network is None:
            return
        for link in self._links:
            fresh = link.missed == 0 and not link.comm_lost
            word = link.axis.step(link.statusword if fresh else None,
                                  enable=False, quick_stop=True)
            self._report_axis_events(link)
            self._send_rpdo(link, word, link.position)
        self._send_sync()

    def safe_state_reached(self) -> bool:
        """Every drive de-energized, or out of reach (then nothing more can be sent)."""
        return all(link.comm_lost or link.axis.de_energized for link in self._links)

    def acknowledge(self) -> None:
        """Operator acknowledge: fault reset (bit 7 edge) and re-arm fault reporting."""
        self._safe = False
        self._bus_error_reported = False
        for link in self._links:
            link.ack_request = True
            link.axis_fault = False
            # Conditions still present after the acknowledge are reported again.
            link.pdo_reported = False
            link.hb_reported = False
            link.clear_error_on_recovery = True

    # ------------------------------------------------------------------ status

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters and the state of every drive."""
        out = super().status()
        drives = {}
        for link in self._links:
            state = link.axis.state
            drives[link.settings.name] = {
                "node_id": link.node_id,
                "state": state.name if state is not None else "UNKNOWN",
                "statusword": link.statusword,
                "position_actual": link.position,
                "heartbeat_lost": link.hb_lost,
                "pdo_lost": link.pdo_lost,
                "error_code": link.error_code,
            }
        out["drives"] = drives
        out["safe_state"] = self._safe
        return out
