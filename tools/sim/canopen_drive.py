"""Simulated CiA 402 drives on a CAN bus: one canopen ``LocalNode`` per drive.

canopen's ``LocalNode`` answers SDO from the EDS. This module adds what a drive does
and ``LocalNode`` does not: NMT with boot-up, heartbeat production, SYNC handling
(latch the RPDO data received before the SYNC, advance the drive model by the SYNC
period, send the TPDOs as mapped by the master over SDO) and EMCY on faults.

Heartbeats are produced on SYNC count (deterministic on the virtual clock) or, when
run standalone, by a real-time timer.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import can
import canopen
import numpy as np
from canopen.nmt import NmtSlave
from canopen.objectdictionary import ObjectDictionary, ODVariable, datatypes

from runtime.drivers.canopen.emcy import EMCY_COB_BASE, encode_emcy
from runtime.drivers.canopen.nmt import HEARTBEAT_COB_BASE, NMT_COB_ID, NmtCommand, NmtState
from runtime.drivers.canopen.object_dictionary import find_variable, load_eds
from runtime.drivers.canopen.pdo_mapping import COB_ID_INVALID, PdoDirection, PdoEntry, PdoLayout
from runtime.drivers.canopen.sync import DEFAULT_SYNC_COB_ID
from runtime.errors import DriverError
from tools.sim.drive_homing import HomeSwitch
from tools.sim.drive_model import Cia402DriveModel, DriveLimits

NOTIFIER_POLL_S = 0.05
PDO_LENGTH_ERROR = 0x8210
DEFAULT_EDS = Path(__file__).resolve().parents[2] / "io_config" / "eds" / "winch_drive.eds"

SyncCallback = Callable[[np.ndarray], None]


class HeartbeatTiming(Enum):
    """How heartbeats are timed."""

    SYNC_COUNT = "sync_count"
    """Every ceil(0x1017 / SYNC period) SYNCs: deterministic on the virtual clock."""
    REAL_TIME = "real_time"
    """A timer thread at the 0x1017 period: for a standalone simulator."""


@dataclass
class _Pdo:
    """A PDO as the drive's mapping objects define it, laid out by the master's own
    :class:`PdoLayout` (one byte code for both ends)."""

    layout: PdoLayout
    transmission_type: int
    sync_count: int = 0
    last_data: bytes | None = None

    @property
    def cob_id(self) -> int:
        return self.layout.cob_id

    @property
    def size_bytes(self) -> int:
        return self.layout.size_bytes


class _SimLocalNode(canopen.LocalNode):
    """canopen's SDO server without its NMT heartbeat hook.

    canopen's ``LocalNode`` registers its NMT slave's ``on_write``, which starts a
    real-time heartbeat timer when 0x1017 is written; the simulator produces its
    heartbeats itself (on SYNC count, deterministic on the virtual clock), so that
    hook is not registered.
    """

    def add_write_callback(self, callback: Callable[..., Any]) -> None:
        if isinstance(getattr(callback, "__self__", None), NmtSlave):
            return
        super().add_write_callback(callback)  # type: ignore[no-untyped-call]


@dataclass
class _Drive:
    name: str
    node_id: int
    od: ObjectDictionary
    model: Cia402DriveModel
    network: canopen.Network | None = None
    local: canopen.LocalNode | None = None
    nmt: NmtState = NmtState.BOOT_UP
    lock: threading.RLock = field(default_factory=threading.RLock)
    rpdos: list[_Pdo] = field(default_factory=list)
    tpdos: list[_Pdo] = field(default_factory=list)
    pending_rpdo: dict[int, bytes] = field(default_factory=dict)
    subscribed: list[tuple[int, Callable[[int, bytearray, float], None]]] = field(
        default_factory=list)
    heartbeat_on: bool = True
    syncs_since_heartbeat: int = 0
    next_heartbeat_s: float = 0.0
    config_dirty: bool = True
    limits_dirty: bool = True
    sync_count: int = 0
    sync_cob_id: int = DEFAULT_SYNC_COB_ID
    # 0x1006 and 0x1017 as stored, re-read at the next SYNC after a write or a boot
    # (a SYNC is handled on every cycle: decoding them each time costs the cycle).
    timing_dirty: bool = True
    period_us: int = 0
    heartbeat_ms: int = 0
    live: dict[tuple[int, int], Callable[[], int]] = field(default_factory=dict)
    is_drive: bool = True
    """A CiA 402 drive (EDS device type profile 402): the drive model runs. Any other
    node (a CiA 401 I/O module) only serves its object dictionary and PDOs."""


_LIMIT_OBJECTS = {0x6065, 0x6066, 0x6081, 0x6083, 0x6085, 0x605A, 0x607D,
                  0x607C, 0x6098, 0x6099, 0x609A, 0x6084, 0x607F}
_TIMING_OBJECTS = {0x1006, 0x1017}


class SimulatedCanopenDrives:
    """Several simulated CiA 402 drives on one CAN channel.

    Parameters
    ----------
    drives
        Drive name -> node id.
    eds
        EDS loaded by every drive (default: the shipped ``winch_drive.eds``), or one
        path per drive name.
    interface, channel
        python-can bus of the drives (each drive opens its own bus on the channel).
    sync_period_ms
        Period by which a SYNC advances the models when 0x1006 is 0.
    initial_positions_counts
        Start positions, one per drive in ``drives`` order (default 0).
    heartbeat_timing
        SYNC count (tests, virtual clock) or real-time timer (standalone).
    on_sync
        Called with :meth:`positions_counts` after every drive processed a SYNC (from
        a receive thread: keep it short).
    home_switches
        Drive name -> the position (counts, in the drive's coordinates at start) of
        the edge of its winch's home switch, active above it (homing mode 6,
        methods 19 and 20); a drive not named has no switch.
    """

    def __init__(
        self,
        drives: Mapping[str, int],
        eds: str | Path | Mapping[str, str | Path] | None = None,
        interface: str = "virtual",
        channel: str = "plc_can0",
        sync_period_ms: float = 10.0,
        initial_positions_counts: Sequence[float] | None = None,
        heartbeat_timing: HeartbeatTiming = HeartbeatTiming.SYNC_COUNT,
        on_sync: SyncCallback | None = None,
        home_switches: Mapping[str, float] | None = None,
    ) -> None:
        if not drives:
            raise DriverError("simulated drives: expected at least one drive")
        if initial_positions_counts is not None and len(initial_positions_counts) != len(drives):
            raise DriverError(f"simulated drives: expected {len(drives)} initial positions, "
                              f"found {len(initial_positions_counts)}")
        self.interface = interface
        self.channel = channel
        self.sync_period_ms = sync_period_ms
        self.heartbeat_timing = heartbeat_timing
        self.on_sync = on_sync
        self._drives: list[_Drive] = []
        for k, (name, node_id) in enumerate(drives.items()):
            path = eds.get(name, DEFAULT_EDS) if isinstance(eds, Mapping) else (eds or DEFAULT_EDS)
            start = 0.0 if initial_positions_counts is None else initial_positions_counts[k]
            edge = (home_switches or {}).get(name)
            model = Cia402DriveModel(DriveLimits(), start,
                                     None if edge is None else HomeSwitch(float(edge)))
            od = load_eds(path, node_id)
            device_type = find_variable(od, 0x1000, 0)
            is_drive = device_type is None or not isinstance(device_type.default, int) or \
                device_type.default & 0xFFFF == 402
            self._drives.append(_Drive(name, node_id, od, model, is_drive=is_drive))
        self._by_node = {d.node_id: d for d in self._drives}
        if len(self._by_node) != len(self._drives):
            raise DriverError("simulated drives: two drives share a node id")
        self._sync_lock = threading.Lock()
        self._sync_done: dict[int, int] = {}
        self._stop = threading.Event()
        self._timer: threading.Thread | None = None
        self._started = False
        self._sync_handlers: dict[int, Callable[[int, bytearray, float], None]] = {}
        self._network: canopen.Network | None = None

    @classmethod
    def from_settings(
        cls,
        settings: Mapping[str, Any],
        interface: str | None = None,
        channel: str | None = None,
        **kwargs: Any,
    ) -> SimulatedCanopenDrives:
        """Drives of a ``canopen`` device's settings (node ids and EDS of each node under
        ``drives`` and ``nodes``: every node is simulated as a CiA 402 drive).

        ``interface``/``channel`` override the settings' values.
        """
        raw = {**(settings.get("drives") or {}), **(settings.get("nodes") or {})}
        drives = {str(n): int(d["node_id"]) for n, d in raw.items()}
        eds = {str(n): str(d["eds"]) for n, d in raw.items() if d.get("eds")}
        return cls(drives, eds=eds,
                   interface=interface or str(settings.get("interface", "virtual")),
                   channel=channel or str(settings.get("channel", "plc_can0")),
                   sync_period_ms=float(settings.get("sync_period_ms", 10.0)), **kwargs)

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Open the drives' bus, power the drives up (boot-up frames).

        All simulated drives share one bus and one receive thread, as drives on one
        cable share one CAN controller each: a frame from the master wakes one thread,
        not one per drive, which keeps the simulator off the PLC's cycle.
        """
        if self._started:
            return
        self._started = True
        try:
            try:
                bus = can.Bus(interface=self.interface, channel=self.channel)
            except (can.CanError, OSError, ValueError, ImportError) as err:
                raise DriverError(f"simulated drives: cannot open {self.interface!r} "
                                  f"channel {self.channel!r}: {err}") from err
            self._network = canopen.Network(bus)
            self._network.NOTIFIER_CYCLE = NOTIFIER_POLL_S
            for d in self._drives:
                self._open_drive(d, self._network)
            self._network.connect()
        except BaseException:
            self.stop()
            raise
        for d in self._drives:
            self._boot(d, reset_node=True)
        if self.heartbeat_timing is HeartbeatTiming.REAL_TIME:
            self._stop.clear()
            self._timer = threading.Thread(target=self._heartbeat_timer,
                                           name="sim-canopen-heartbeat", daemon=True)
            self._timer.start()

    def _open_drive(self, d: _Drive, network: canopen.Network) -> None:
        local = _SimLocalNode(d.node_id, d.od)
        network.add_node(local)
        # Our NMT replaces canopen's: it goes PRE-OPERATIONAL after boot-up and times
        # heartbeats on SYNC count; canopen's would start a real-time timer on 0x1017.
        network.unsubscribe(NMT_COB_ID, local.nmt.on_command)
        local.add_read_callback(  # type: ignore[no-untyped-call]
            lambda **kw: self._on_read(d, **kw))
        local.add_write_callback(
            lambda **kw: self._on_write(d, **kw))
        network.subscribe(NMT_COB_ID, lambda cid, data, ts: self._on_nmt(d, data))
        d.sync_cob_id = self._sync_cob_id(d)
        network.subscribe(d.sync_cob_id, self._sync_handler(d))
        d.network = network
        d.local = local

    def stop(self) -> None:
        """Stop the timer and every bus (safe to call twice)."""
        self._stop.set()
        if self._timer is not None:
            self._timer.join(timeout=2.0)
            self._timer = None
        for d in self._drives:
            d.network, d.local = None, None
        network, self._network = self._network, None
        if network is not None:
            try:
                network.disconnect()
            except Exception:  # a dead notifier must not keep the bus open
                if network.bus is not None:
                    network.bus.shutdown()
        self._started = False

    def __enter__(self) -> SimulatedCanopenDrives:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ inspection

    @property
    def node_ids(self) -> list[int]:
        """Node ids in drive order."""
        return [d.node_id for d in self._drives]

    def model(self, node_id: int) -> Cia402DriveModel:
        """The drive model of ``node_id`` (lock-free: read between cycles)."""
        return self._drive(node_id).model


    def positions_counts(self) -> np.ndarray:
        """True positions (counts), shape (n_drives,), int64, in drive order."""
        out = np.empty(len(self._drives), dtype=np.int64)
        for k, d in enumerate(self._drives):
            with d.lock:
                out[k] = d.model.position_actual_counts
        return out

    def _drive(self, node_id: int) -> _Drive:
        try:
            return self._by_node[node_id]
        except KeyError:
            raise DriverError(f"no simulated drive with node id {node_id}; "
                              f"have {sorted(self._by_node)}") from None

    # ------------------------------------------------------------------ I/O values

    def set_object(self, node_id: int, index: int, subindex: int, value: int) -> None:
        """Set an object of a node as its application would (e.g. a CiA 401 input
        0x6000.1, sent in the next TPDO)."""
        d = self._drive(node_id)
        var = find_variable(d.od, index, subindex)
        if var is None:
            raise DriverError(f"node {node_id}: 0x{index:04X}sub{subindex} is not in its EDS")
        with d.lock:
            if d.local is not None:
                d.local.data_store.setdefault(index, {})[subindex] = bytes(var.encode_raw(value))

    def object_value(self, node_id: int, index: int, subindex: int) -> int:
        """Present integer value of an object of a node (e.g. an output an RPDO set)."""
        d = self._drive(node_id)
        with d.lock:
            return self._value(d, index, subindex)

    # ------------------------------------------------------------------ fault injection

    def stop_heartbeat(self, node_id: int) -> None:
        """The drive stops producing heartbeats (PDOs continue)."""
        with self._drive(node_id).lock:
            self._drive(node_id).heartbeat_on = False

    def go_silent(self, node_id: int) -> None:
        """The drive sends nothing any more (cable cut): no PDO, heartbeat, EMCY or SDO."""
        d = self._drive(node_id)
        with d.lock:
            d.model.silent = True
            if d.network is not None and d.local is not None:
                d.network.unsubscribe(d.local.sdo.rx_cobid, d.local.sdo.on_request)

    def inject_emcy(self, node_id: int, code: int) -> None:
        """The drive faults with ``code``: EMCY and FAULT at the next SYNC."""
        d = self._drive(node_id)
        with d.lock:
            d.model.inject_fault(code)

    def inject_following_error(self, node_id: int) -> None:
        """The drive detects a following error at the next SYNC (EMCY 0x8611, FAULT)."""
        d = self._drive(node_id)
        with d.lock:
            d.model.inject_following_error()

    def refuse_enable(self, node_id: int, refuse: bool = True) -> None:
        """The drive ignores the commands that lead to OPERATION_ENABLED."""
        d = self._drive(node_id)
        with d.lock:
            d.model.refuse_enable = refuse

    # ------------------------------------------------------------------ object dictionary

    def _sync_cob_id(self, d: _Drive) -> int:
        if find_variable(d.od, 0x1005, 0) is None:
            return DEFAULT_SYNC_COB_ID
        return (self._stored(d, 0x1005, 0) or DEFAULT_SYNC_COB_ID) & 0x7FF

    def _sync_handler(self, d: _Drive) -> Callable[[int, bytearray, float], None]:
        handlers = self._sync_handlers
        if d.node_id not in handlers:
            handlers[d.node_id] = lambda cid, data, ts: self._on_sync(d)
        return handlers[d.node_id]

    def _stored(self, d: _Drive, index: int, subindex: int) -> int:
        """Integer value of an object as the SDO server holds it (stored or EDS default)."""
        local = d.local
        var = find_variable(d.od, index, subindex)
        if var is None:
            return 0
        if local is not None:
            raw = local.data_store.get(index, {}).get(subindex)
            if raw is not None:
                value = var.decode_raw(raw)
                return int(value) if isinstance(value, (int, float)) else 0
        default = var.default
        return int(default) if isinstance(default, (int, float)) else 0

    def _live_value(self, d: _Drive, index: int, subindex: int) -> int | None:
        if not d.is_drive:
            return None
        live = d.live
        if not live:
            live.update(self._live_getters(d.model))
        getter = live.get((index, subindex))
        return None if getter is None else getter()

    @staticmethod
    def _live_getters(m: Cia402DriveModel) -> dict[tuple[int, int], Callable[[], int]]:
        """Objects the drive model holds, read live (built once per drive)."""
        return {
            (0x6041, 0): m.statusword,
            (0x6064, 0): lambda: m.position_actual_counts,
            (0x606C, 0): lambda: m.velocity_actual_counts_s,
            (0x6077, 0): lambda: m.torque_actual_permille,
            (0x6061, 0): lambda: m.mode_display,
            (0x6062, 0): lambda: round(m.demand_counts),
            (0x60F4, 0): lambda: round(m.following_error_counts),
            (0x603F, 0): lambda: m.error_code,
            (0x1001, 0): lambda: m.error_register,
            (0x6040, 0): lambda: m.controlword,
            (0x607A, 0): lambda: m.target_counts,
            (0x6060, 0): lambda: m.mode_requested,
            (0x60FF, 0): lambda: round(m.pv.target_velocity),
        }

    def _value(self, d: _Drive, index: int, subindex: int) -> int:
        live = self._live_value(d, index, subindex)
        return self._stored(d, index, subindex) if live is None else live

    def _on_read(self, d: _Drive, index: int, subindex: int, od: ODVariable) -> int | None:
        with d.lock:
            return self._live_value(d, index, subindex)

    def _on_write(self, d: _Drive, index: int, subindex: int, od: ODVariable,
                  data: bytes) -> None:
        with d.lock:
            value = od.decode_raw(data)
            if not isinstance(value, int):
                return
            if not d.is_drive:
                if 0x1400 <= index <= 0x1BFF or index == 0x1005:
                    d.config_dirty = True
                elif index in _TIMING_OBJECTS:
                    d.timing_dirty = True
                return
            if index == 0x6040:
                d.model.apply_controlword(value)
            elif index == 0x607A:
                d.model.set_target(value)
            elif index == 0x6060:
                d.model.set_mode(value)
            elif index == 0x60FF:
                d.model.set_target_velocity(value)
            elif 0x1400 <= index <= 0x1BFF or index == 0x1005:
                d.config_dirty = True
            elif index in _LIMIT_OBJECTS:
                d.limits_dirty = True
            elif index in _TIMING_OBJECTS:
                d.timing_dirty = True

    def _reload_limits(self, d: _Drive) -> None:
        lim = d.model.limits

        def get(index: int, sub: int, current: float) -> float:
            return float(self._stored(d, index, sub)) if find_variable(d.od, index, sub) \
                else current

        lim.following_error_window_counts = get(0x6065, 0, lim.following_error_window_counts)
        lim.following_error_timeout_s = get(0x6066, 0, lim.following_error_timeout_s * 1000) / 1000
        lim.max_velocity_counts_s = get(0x6081, 0, lim.max_velocity_counts_s)
        lim.max_acceleration_counts_s2 = get(0x6083, 0, lim.max_acceleration_counts_s2)
        lim.quick_stop_deceleration_counts_s2 = get(0x6085, 0,
                                                    lim.quick_stop_deceleration_counts_s2)
        lim.quick_stop_option = int(get(0x605A, 0, lim.quick_stop_option))
        lim.min_position_counts = int(get(0x607D, 1, lim.min_position_counts))
        lim.max_position_counts = int(get(0x607D, 2, lim.max_position_counts))
        pp = d.model.profile
        pp.profile_velocity_counts_s = get(0x6081, 0, pp.profile_velocity_counts_s)
        pp.max_profile_velocity_counts_s = get(0x607F, 0, pp.max_profile_velocity_counts_s)
        pp.acceleration_counts_s2 = get(0x6083, 0, pp.acceleration_counts_s2)
        pp.deceleration_counts_s2 = get(0x6084, 0, pp.deceleration_counts_s2)
        hp = d.model.homing.parameters
        hp.method = int(get(0x6098, 0, hp.method))
        hp.switch_speed_counts_s = get(0x6099, 1, hp.switch_speed_counts_s)
        hp.zero_speed_counts_s = get(0x6099, 2, hp.zero_speed_counts_s)
        hp.acceleration_counts_s2 = get(0x609A, 0, hp.acceleration_counts_s2)
        hp.home_offset_counts = int(get(0x607C, 0, hp.home_offset_counts))
        d.limits_dirty = False

    def _read_pdos(self, d: _Drive, direction: PdoDirection) -> list[_Pdo]:
        comm_base, map_base = direction.communication_base, direction.mapping_base
        out = []
        for k in range(512):
            if find_variable(d.od, comm_base + k, 1) is None:
                continue
            cob = self._stored(d, comm_base + k, 1)
            if cob & COB_ID_INVALID:
                continue
            count = self._stored(d, map_base + k, 0)
            entries = []
            for sub in range(1, count + 1):
                value = self._stored(d, map_base + k, sub)
                index, subindex, bits = value >> 16, (value >> 8) & 0xFF, value & 0xFF
                var = find_variable(d.od, index, subindex)
                data_type = int(var.data_type or 0) if var is not None else 0
                signed = var is not None and var.data_type in datatypes.SIGNED_TYPES
                entries.append(PdoEntry(index, subindex, bits, signed,
                                        var.name if var is not None else "", data_type))
            layout = PdoLayout(direction, k + 1, cob & 0x7FF, tuple(entries))
            out.append(_Pdo(layout, self._stored(d, comm_base + k, 2)))
        return out

    def _reconfigure(self, d: _Drive) -> None:
        network = d.network
        if network is None:
            return
        # The drives share one network: remove only this drive's own handlers.
        for cob, handler in d.subscribed:
            network.unsubscribe(cob, handler)
        d.rpdos = self._read_pdos(d, PdoDirection.RPDO)
        d.tpdos = self._read_pdos(d, PdoDirection.TPDO)
        d.subscribed = []
        for pdo in d.rpdos:
            handler = self._rpdo_handler(d, pdo)
            network.subscribe(pdo.cob_id, handler)
            d.subscribed.append((pdo.cob_id, handler))
        d.pending_rpdo.clear()
        cob = self._sync_cob_id(d)
        if cob != d.sync_cob_id:
            network.unsubscribe(d.sync_cob_id, self._sync_handler(d))
            network.subscribe(cob, self._sync_handler(d))
            d.sync_cob_id = cob
        d.config_dirty = False

    def _rpdo_handler(self, d: _Drive, pdo: _Pdo) -> Callable[[int, bytearray, float], None]:
        def handler(can_id: int, data: bytearray, timestamp: float) -> None:
            self._on_rpdo(d, pdo, data)
        return handler

    # ------------------------------------------------------------------ protocol

    def _send(self, d: _Drive, cob_id: int, data: bytes) -> None:
        if d.model.silent or d.network is None:
            return
        # A simulated device that cannot send just stays quiet.
        with contextlib.suppress(can.CanError, OSError):
            d.network.send_message(cob_id, data)

    def _boot(self, d: _Drive, reset_node: bool) -> None:
        with d.lock:
            if d.local is not None:
                if reset_node:
                    d.local.data_store.clear()
                    d.model.reset()
                else:
                    for index in [i for i in d.local.data_store if 0x1000 <= i <= 0x1FFF]:
                        del d.local.data_store[index]
            d.limits_dirty = True
            d.config_dirty = True
            d.timing_dirty = True
            d.syncs_since_heartbeat = 0
            self._send(d, HEARTBEAT_COB_BASE + d.node_id, bytes((NmtState.BOOT_UP.value,)))
            d.nmt = NmtState.PRE_OPERATIONAL
            d.next_heartbeat_s = time.monotonic()

    def _on_nmt(self, d: _Drive, data: bytes | bytearray) -> None:
        if len(data) < 2 or data[1] not in (0, d.node_id) or d.model.silent:
            return
        try:
            command = NmtCommand(data[0])
        except ValueError:
            return
        if command in (NmtCommand.RESET_NODE, NmtCommand.RESET_COMMUNICATION):
            self._boot(d, reset_node=command is NmtCommand.RESET_NODE)
            return
        with d.lock:
            if command is NmtCommand.START:
                self._reconfigure(d)
                d.nmt = NmtState.OPERATIONAL
            elif command is NmtCommand.STOP:
                d.nmt = NmtState.STOPPED
            elif command is NmtCommand.ENTER_PRE_OPERATIONAL:
                d.nmt = NmtState.PRE_OPERATIONAL

    def _on_rpdo(self, d: _Drive, pdo: _Pdo, data: bytes | bytearray) -> None:
        with d.lock:
            if d.nmt is not NmtState.OPERATIONAL:
                return
            if len(data) < pdo.size_bytes:
                d.model.inject_fault(PDO_LENGTH_ERROR)
                return
            if pdo.transmission_type <= 240:
                d.pending_rpdo[pdo.cob_id] = bytes(data)
            else:
                self._apply_rpdo(d, pdo, bytes(data))

    def _apply_rpdo(self, d: _Drive, pdo: _Pdo, data: bytes) -> None:
        word: int | None = None
        values = pdo.layout.unpack(data)
        for e, value in zip(pdo.layout.entries, values, strict=True):
            index, subindex = e.index, e.subindex
            if d.is_drive and (index, subindex) == (0x6040, 0):
                word = int(value)  # after the other objects: the target belongs to it
            elif d.is_drive and (index, subindex) == (0x607A, 0):
                d.model.set_target(int(value))
            elif d.is_drive and (index, subindex) == (0x6060, 0):
                d.model.set_mode(int(value))
            elif d.is_drive and (index, subindex) == (0x60FF, 0):
                d.model.set_target_velocity(int(value))
            elif d.local is not None and find_variable(d.od, index, subindex) is not None:
                d.local.data_store.setdefault(index, {})[subindex] = \
                    PdoLayout(pdo.layout.direction, 1, 0, (e,)).pack([value])
                if index in _TIMING_OBJECTS:
                    d.timing_dirty = True
        if word is not None:
            d.model.apply_controlword(word)

    def _on_sync(self, d: _Drive) -> None:
        with d.lock:
            d.sync_count += 1
            if d.config_dirty and d.nmt is NmtState.OPERATIONAL:
                self._reconfigure(d)
            if d.limits_dirty:
                self._reload_limits(d)
            if d.timing_dirty:
                d.period_us = self._stored(d, 0x1006, 0)
                d.heartbeat_ms = self._stored(d, 0x1017, 0)
                d.timing_dirty = False
            if d.nmt is NmtState.OPERATIONAL:
                for pdo in d.rpdos:
                    data = d.pending_rpdo.pop(pdo.cob_id, None)
                    if data is not None:
                        self._apply_rpdo(d, pdo, data)
            period_us = d.period_us
            if d.is_drive:
                d.model.advance(period_us / 1e6 if period_us > 0
                                else self.sync_period_ms / 1000)
            if self.heartbeat_timing is HeartbeatTiming.SYNC_COUNT:
                self._heartbeat_on_sync(d)
            for code, register in d.model.take_emcy():
                self._send(d, EMCY_COB_BASE + d.node_id, encode_emcy(code, register))
            if d.nmt is NmtState.OPERATIONAL:
                self._send_tpdos(d)
            count = d.sync_count
        self._sync_finished(count)

    def _heartbeat_on_sync(self, d: _Drive) -> None:
        period_ms = d.heartbeat_ms
        if period_ms <= 0 or not d.heartbeat_on:
            return
        d.syncs_since_heartbeat += 1
        every = max(1, round(period_ms / self.sync_period_ms))
        if d.syncs_since_heartbeat >= every:
            d.syncs_since_heartbeat = 0
            self._send(d, HEARTBEAT_COB_BASE + d.node_id, bytes((d.nmt.value,)))

    def _send_tpdos(self, d: _Drive) -> None:
        for pdo in d.tpdos:
            t = pdo.transmission_type
            if 252 <= t <= 253:
                continue  # RTR-only
            payload = pdo.layout.pack([self._value(d, e.index, e.subindex)
                                       for e in pdo.layout.entries])
            if 1 <= t <= 240:
                pdo.sync_count += 1
                if pdo.sync_count < t:
                    continue
                pdo.sync_count = 0
            elif payload == pdo.last_data:
                continue  # acyclic (0) and event-driven (254/255): on change only
            pdo.last_data = payload
            self._send(d, pdo.cob_id, payload)

    def _sync_finished(self, count: int) -> None:
        callback = self.on_sync
        if callback is None:
            return
        with self._sync_lock:
            done = self._sync_done.get(count, 0) + 1
            if done < len(self._drives):
                self._sync_done[count] = done
                return
            self._sync_done.pop(count, None)
        callback(self.positions_counts())

    def _heartbeat_timer(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            wait_s = 0.05
            for d in self._drives:
                with d.lock:
                    period_ms = self._stored(d, 0x1017, 0)
                    if period_ms <= 0 or not d.heartbeat_on or d.network is None:
                        continue
                    if now >= d.next_heartbeat_s:
                        self._send(d, HEARTBEAT_COB_BASE + d.node_id, bytes((d.nmt.value,)))
                        d.next_heartbeat_s = max(d.next_heartbeat_s + period_ms / 1000, now)
                    wait_s = min(wait_s, d.next_heartbeat_s - now)
            self._stop.wait(max(wait_s, 0.0005))


def run_drive_simulator(
    settings: Mapping[str, Any],
    interface: str | None,
    channel: str | None,
    stop_event: threading.Event,
) -> None:
    """Run the simulated drives of a ``canopen`` device's settings until ``stop_event``.

    For ``plc sim drives CONFIG --interface I --channel C``: real-time heartbeats, the
    drives advance on the SYNCs of whatever master is on the bus.
    """
    sims = SimulatedCanopenDrives.from_settings(settings, interface=interface, channel=channel,
                                                heartbeat_timing=HeartbeatTiming.REAL_TIME)
    sims.start()
    try:
        stop_event.wait()
    finally:
        sims.stop()
