"""One simulated CANopen node on the simulator's shared network: NMT with boot-up,
heartbeat production, SYNC handling (latch the RPDO data received before the SYNC,
advance the drive model by the SYNC period, send the TPDOs as mapped by the master
over SDO) and EMCY on faults.

A CiA 402 drive (EDS device type profile 402) runs its drive model
(:class:`DriveObjects`); any other node (a CiA 401 I/O module) only serves its object
dictionary and PDOs.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from enum import Enum

import can
import canopen
from canopen.objectdictionary import ObjectDictionary, ODVariable

from runtime.drivers.canopen.emcy import EMCY_COB_BASE, encode_emcy
from runtime.drivers.canopen.nmt import HEARTBEAT_COB_BASE, NMT_COB_ID, NmtCommand, NmtState
from runtime.drivers.canopen.object_dictionary import find_variable
from runtime.drivers.canopen.pdo_mapping import PdoDirection, PdoLayout
from runtime.drivers.canopen.sync import DEFAULT_SYNC_COB_ID
from runtime.drivers.cia402.objects import Cia402Object
from tools.sim.drive_model import Cia402DriveModel
from tools.sim.drive_objects import LIMIT_OBJECTS, DriveObjects
from tools.sim.node_pdos import SimPdo, read_pdos
from tools.sim.sdo_server import SimLocalNode, stored_value

PDO_LENGTH_ERROR = 0x8210
"""EMCY error code of an RPDO shorter than its mapping."""
SYNC_COB_ID_OBJECT = 0x1005
COMMUNICATION_CYCLE = 0x1006
PRODUCER_HEARTBEAT = 0x1017
TIMING_OBJECTS = frozenset({COMMUNICATION_CYCLE, PRODUCER_HEARTBEAT})
PDO_OBJECTS = range(0x1400, 0x1C00)
"""Communication and mapping parameters of the RPDOs and TPDOs."""
Handler = Callable[[int, bytearray, float], None]


class HeartbeatTiming(Enum):
    """How heartbeats are timed."""

    SYNC_COUNT = "sync_count"
    """Every ceil(0x1017 / SYNC period) SYNCs: deterministic on the virtual clock."""
    REAL_TIME = "real_time"
    """A timer thread at the 0x1017 period: for a standalone simulator."""


class SimulatedNode:
    """One node: its SDO server, NMT state, PDOs and (a drive) its model.

    Parameters
    ----------
    name, node_id
        The node's name and id.
    od
        Its object dictionary (from its EDS).
    model
        Its application: the drive model (a CiA 401 node uses only its fault
        injection, silence and EMCY queue).
    is_drive
        A CiA 402 drive: the model runs and holds the drive's objects.
    """

    def __init__(self, name: str, node_id: int, od: ObjectDictionary,
                 model: Cia402DriveModel, is_drive: bool) -> None:
        self.name = name
        self.node_id = node_id
        self.od = od
        self.model = model
        self.drive = DriveObjects(model) if is_drive else None
        self.network: canopen.Network | None = None
        self.local: canopen.LocalNode | None = None
        self.nmt = NmtState.BOOT_UP
        self.lock = threading.RLock()
        self.rpdos: list[SimPdo] = []
        self.tpdos: list[SimPdo] = []
        self.pending_rpdo: dict[int, bytes] = {}
        self.subscribed: list[tuple[int, Handler]] = []
        self.heartbeat_on = True
        self.syncs_since_heartbeat = 0
        self.next_heartbeat_s = 0.0
        self.config_dirty = True
        self.limits_dirty = True
        self.sync_count = 0
        self.sync_cob_id = DEFAULT_SYNC_COB_ID
        # 0x1006 and 0x1017 as stored, re-read at the next SYNC after a write or a boot
        # (a SYNC is handled on every cycle: decoding them each time costs the cycle).
        self.timing_dirty = True
        self.period_us = 0
        self.heartbeat_ms = 0
        self.on_sync_frame: Handler = lambda cid, data, ts: None
        """The SYNC handler subscribed (set by the simulator, one per node)."""

    @property
    def is_drive(self) -> bool:
        return self.drive is not None

    def open(self, network: canopen.Network, on_sync: Handler) -> None:
        """Join ``network``: SDO server, NMT and SYNC handlers."""
        local = SimLocalNode(self.node_id, self.od)
        network.add_node(local)
        # Our NMT replaces canopen's: it goes PRE-OPERATIONAL after boot-up and times
        # heartbeats on SYNC count; canopen's would start a real-time timer on 0x1017.
        network.unsubscribe(NMT_COB_ID, local.nmt.on_command)
        local.add_read_callback(  # type: ignore[no-untyped-call]
            lambda **kw: self._on_read(**kw))
        local.add_write_callback(
            lambda **kw: self._on_write(**kw))
        network.subscribe(NMT_COB_ID, lambda cid, data, ts: self.on_nmt(data))
        self.sync_cob_id = self._sync_cob_id()
        self.on_sync_frame = on_sync
        network.subscribe(self.sync_cob_id, on_sync)
        self.network = network
        self.local = local

    # ------------------------------------------------------------------ objects

    def stored(self, index: int, subindex: int) -> int:
        """Integer value of an object as the SDO server holds it."""
        return stored_value(self.od, self.local, index, subindex)

    def value(self, index: int, subindex: int) -> int:
        """Present value: the model's (a drive's live object) or the stored one."""
        live = self.drive.live(index, subindex) if self.drive is not None else None
        return self.stored(index, subindex) if live is None else live

    def _sync_cob_id(self) -> int:
        if find_variable(self.od, SYNC_COB_ID_OBJECT, 0) is None:
            return DEFAULT_SYNC_COB_ID
        return (self.stored(SYNC_COB_ID_OBJECT, 0) or DEFAULT_SYNC_COB_ID) & 0x7FF

    def _on_read(self, index: int, subindex: int, od: ODVariable) -> int | None:
        with self.lock:
            return self.drive.live(index, subindex) if self.drive is not None else None

    def _on_write(self, index: int, subindex: int, od: ODVariable, data: bytes) -> None:
        with self.lock:
            value = od.decode_raw(data)
            if not isinstance(value, int):
                return
            if self.drive is not None and self.drive.write(index, value):
                return
            if index in PDO_OBJECTS or index == SYNC_COB_ID_OBJECT:
                self.config_dirty = True
            elif self.drive is not None and index in LIMIT_OBJECTS:
                self.limits_dirty = True
            elif index in TIMING_OBJECTS:
                self.timing_dirty = True

    def _reload_limits(self) -> None:
        if self.drive is not None:
            def get(index: int, sub: int, current: float) -> float:
                return float(self.stored(index, sub)) \
                    if find_variable(self.od, index, sub) else current
            self.drive.reload_limits(get)
        self.limits_dirty = False

    def _reconfigure(self) -> None:
        network = self.network
        if network is None:
            return
        # The nodes share one network: remove only this node's own handlers.
        for cob, handler in self.subscribed:
            network.unsubscribe(cob, handler)
        self.rpdos = read_pdos(self.od, self.stored, PdoDirection.RPDO)
        self.tpdos = read_pdos(self.od, self.stored, PdoDirection.TPDO)
        self.subscribed = []
        for pdo in self.rpdos:
            handler = self._rpdo_handler(pdo)
            network.subscribe(pdo.cob_id, handler)
            self.subscribed.append((pdo.cob_id, handler))
        self.pending_rpdo.clear()
        cob = self._sync_cob_id()
        if cob != self.sync_cob_id:
            network.unsubscribe(self.sync_cob_id, self.on_sync_frame)
            network.subscribe(cob, self.on_sync_frame)
            self.sync_cob_id = cob
        self.config_dirty = False

    def _rpdo_handler(self, pdo: SimPdo) -> Handler:
        def handler(can_id: int, data: bytearray, timestamp: float) -> None:
            self._on_rpdo(pdo, data)
        return handler

    # ------------------------------------------------------------------ protocol

    def send(self, cob_id: int, data: bytes) -> None:
        """One frame, unless the node is silent or off the bus."""
        if self.model.silent or self.network is None:
            return
        # A simulated device that cannot send just stays quiet.
        with contextlib.suppress(can.CanError, OSError):
            self.network.send_message(cob_id, data)

    def send_heartbeat(self) -> None:
        """The node's heartbeat with its NMT state."""
        self.send(HEARTBEAT_COB_BASE + self.node_id, bytes((self.nmt.value,)))

    def boot(self, reset_node: bool) -> None:
        """Power-up or NMT reset: the boot-up frame, then PRE-OPERATIONAL."""
        with self.lock:
            if self.local is not None:
                if reset_node:
                    self.local.data_store.clear()
                    self.model.reset()
                else:
                    for index in [i for i in self.local.data_store if 0x1000 <= i <= 0x1FFF]:
                        del self.local.data_store[index]
            self.limits_dirty = True
            self.config_dirty = True
            self.timing_dirty = True
            self.syncs_since_heartbeat = 0
            self.send(HEARTBEAT_COB_BASE + self.node_id, bytes((NmtState.BOOT_UP.value,)))
            self.nmt = NmtState.PRE_OPERATIONAL
            self.next_heartbeat_s = time.monotonic()

    def on_nmt(self, data: bytes | bytearray) -> None:
        """An NMT command addressed to this node (or to all)."""
        if len(data) < 2 or data[1] not in (0, self.node_id) or self.model.silent:
            return
        try:
            command = NmtCommand(data[0])
        except ValueError:
            return
        if command in (NmtCommand.RESET_NODE, NmtCommand.RESET_COMMUNICATION):
            self.boot(reset_node=command is NmtCommand.RESET_NODE)
            return
        with self.lock:
            if command is NmtCommand.START:
                self._reconfigure()
                self.nmt = NmtState.OPERATIONAL
            elif command is NmtCommand.STOP:
                self.nmt = NmtState.STOPPED
            elif command is NmtCommand.ENTER_PRE_OPERATIONAL:
                self.nmt = NmtState.PRE_OPERATIONAL

    def _on_rpdo(self, pdo: SimPdo, data: bytes | bytearray) -> None:
        with self.lock:
            if self.nmt is not NmtState.OPERATIONAL:
                return
            if len(data) < pdo.size_bytes:
                self.model.inject_fault(PDO_LENGTH_ERROR)
                return
            if pdo.transmission_type <= 240:
                self.pending_rpdo[pdo.cob_id] = bytes(data)
            else:
                self._apply_rpdo(pdo, bytes(data))

    def _apply_rpdo(self, pdo: SimPdo, data: bytes) -> None:
        word: int | None = None
        values = pdo.layout.unpack(data)
        drive = self.drive
        for e, value in zip(pdo.layout.entries, values, strict=True):
            index, subindex = e.index, e.subindex
            if drive is not None and (index, subindex) == (Cia402Object.CONTROLWORD, 0):
                word = int(value)  # after the other objects: the target belongs to it
            elif drive is not None and subindex == 0 and drive.write(index, int(value)):
                pass
            elif self.local is not None and find_variable(self.od, index, subindex) is not None:
                self.local.data_store.setdefault(index, {})[subindex] = \
                    PdoLayout(pdo.layout.direction, 1, 0, (e,)).pack([value])
                if index in TIMING_OBJECTS:
                    self.timing_dirty = True
        if word is not None:
            self.model.apply_controlword(word)

    def on_sync(self, heartbeat_timing: HeartbeatTiming, sync_period_ms: float) -> int:
        """One SYNC: latch the RPDOs, advance the model, heartbeat, EMCY, TPDOs; the
        node's SYNC count."""
        with self.lock:
            self.sync_count += 1
            if self.config_dirty and self.nmt is NmtState.OPERATIONAL:
                self._reconfigure()
            if self.limits_dirty:
                self._reload_limits()
            if self.timing_dirty:
                self.period_us = self.stored(COMMUNICATION_CYCLE, 0)
                self.heartbeat_ms = self.stored(PRODUCER_HEARTBEAT, 0)
                self.timing_dirty = False
            if self.nmt is NmtState.OPERATIONAL:
                for pdo in self.rpdos:
                    data = self.pending_rpdo.pop(pdo.cob_id, None)
                    if data is not None:
                        self._apply_rpdo(pdo, data)
            period_us = self.period_us
            if self.drive is not None:
                self.model.advance(period_us / 1e6 if period_us > 0
                                   else sync_period_ms / 1000)
            if heartbeat_timing is HeartbeatTiming.SYNC_COUNT:
                self._heartbeat_on_sync(sync_period_ms)
            for code, register in self.model.take_emcy():
                self.send(EMCY_COB_BASE + self.node_id, encode_emcy(code, register))
            if self.nmt is NmtState.OPERATIONAL:
                self._send_tpdos()
            return self.sync_count

    def _heartbeat_on_sync(self, sync_period_ms: float) -> None:
        period_ms = self.heartbeat_ms
        if period_ms <= 0 or not self.heartbeat_on:
            return
        self.syncs_since_heartbeat += 1
        every = max(1, round(period_ms / sync_period_ms))
        if self.syncs_since_heartbeat >= every:
            self.syncs_since_heartbeat = 0
            self.send_heartbeat()

    def _send_tpdos(self) -> None:
        for pdo in self.tpdos:
            t = pdo.transmission_type
            if 252 <= t <= 253:
                continue  # RTR-only
            payload = pdo.layout.pack([self.value(e.index, e.subindex)
                                       for e in pdo.layout.entries])
            if 1 <= t <= 240:
                pdo.sync_count += 1
                if pdo.sync_count < t:
                    continue
                pdo.sync_count = 0
            elif payload == pdo.last_data:
                continue  # acyclic (0) and event-driven (254/255): on change only
            pdo.last_data = payload
            self.send(pdo.cob_id, payload)

    def heartbeat_due(self, now: float) -> float | None:
        """Real-time heartbeats: send one when due; how long until the next (None:
        this node produces none)."""
        period_ms = self.stored(PRODUCER_HEARTBEAT, 0)
        if period_ms <= 0 or not self.heartbeat_on or self.network is None:
            return None
        if now >= self.next_heartbeat_s:
            self.send_heartbeat()
            self.next_heartbeat_s = max(self.next_heartbeat_s + period_ms / 1000, now)
        return self.next_heartbeat_s - now
