"""Simulated CiA 402 drives (and CiA 401 I/O nodes) on a CAN bus: one canopen
``LocalNode`` per node, all on one shared network.

Each node is a :class:`~tools.sim.canopen_node.SimulatedNode` (NMT with boot-up,
heartbeat production, SYNC handling, EMCY on faults; a drive runs its model through
:mod:`tools.sim.drive_objects`); this module holds the set of them on one channel, the
inspection and fault injection the tests use, and the standalone simulator.

Heartbeats are produced on SYNC count (deterministic on the virtual clock) or, when
run standalone, by a real-time timer.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import can
import canopen
import numpy as np

from runtime.drivers.canopen.object_dictionary import find_variable, load_eds
from runtime.errors import DriverError
from tools.sim.canopen_node import HeartbeatTiming, SimulatedNode
from tools.sim.drive_homing import HomeSwitch
from tools.sim.drive_model import Cia402DriveModel, DriveLimits

NOTIFIER_POLL_S = 0.05
DEVICE_TYPE = 0x1000
"""CiA 301 device type: the profile number in its low 16 bits."""
DEFAULT_EDS = Path(__file__).resolve().parents[2] / "io_config" / "eds" / "winch_drive.eds"

SyncCallback = Callable[[np.ndarray], None]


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
        self._drives: list[SimulatedNode] = []
        for k, (name, node_id) in enumerate(drives.items()):
            path = eds.get(name, DEFAULT_EDS) if isinstance(eds, Mapping) else (eds or DEFAULT_EDS)
            start = 0.0 if initial_positions_counts is None else initial_positions_counts[k]
            edge = (home_switches or {}).get(name)
            model = Cia402DriveModel(DriveLimits(), start,
                                     None if edge is None else HomeSwitch(float(edge)))
            od = load_eds(path, node_id)
            device_type = find_variable(od, DEVICE_TYPE, 0)
            is_drive = device_type is None or not isinstance(device_type.default, int) or \
                device_type.default & 0xFFFF == 402
            self._drives.append(SimulatedNode(name, node_id, od, model, is_drive))
        self._by_node = {d.node_id: d for d in self._drives}
        if len(self._by_node) != len(self._drives):
            raise DriverError("simulated drives: two drives share a node id")
        self._sync_lock = threading.Lock()
        self._sync_done: dict[int, int] = {}
        self._stop = threading.Event()
        self._timer: threading.Thread | None = None
        self._started = False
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
                d.open(self._network, self._sync_handler(d))
            self._network.connect()
        except BaseException:
            self.stop()
            raise
        for d in self._drives:
            d.boot(reset_node=True)
        if self.heartbeat_timing is HeartbeatTiming.REAL_TIME:
            self._stop.clear()
            self._timer = threading.Thread(target=self._heartbeat_timer,
                                           name="sim-canopen-heartbeat", daemon=True)
            self._timer.start()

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

    def _drive(self, node_id: int) -> SimulatedNode:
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
            return d.value(index, subindex)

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

    # ------------------------------------------------------------------ SYNC

    def _sync_handler(self, d: SimulatedNode) -> Callable[[int, bytearray, float], None]:
        def handler(can_id: int, data: bytearray, timestamp: float) -> None:
            self._sync_finished(d.on_sync(self.heartbeat_timing, self.sync_period_ms))
        return handler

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
                    left = d.heartbeat_due(now)
                if left is not None:
                    wait_s = min(wait_s, left)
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
