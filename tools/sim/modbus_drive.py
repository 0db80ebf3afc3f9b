"""Simulated CiA 402 winch drives behind Modbus TCP, in the register map of the project.

Each drive is a bus-free :class:`~tools.sim.drive_model.Cia402DriveModel`; its objects
live in holding registers laid out by the drive register map. A write of the
controlword, target position, mode of operation or a profile object (0x6081, 0x6083,
0x6084, 0x60FF) reaches the model at once (the profile and the target before the
controlword when one request carries them); the statusword, mode display,
position actual and error code are refreshed after every write and every
:meth:`SimulatedModbusDrives.step`. Time advances only by ``step(dt_s)`` (the
simulation harness calls it once per cycle, when no exchange is in flight, i.e.
after the master's ``await_inputs``), or by a real-time timer in
:func:`run_drive_simulator`.
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from runtime.drivers.modbus.drive import ModbusDrives
from runtime.drivers.modbus.drive_register_map import DriveObject, DriveRegisterMap
from tools.sim.drive_homing import HomeSwitch
from tools.sim.drive_model import Cia402DriveModel, DriveLimits
from tools.sim.modbus_server import RegisterImage, ThreadedModbusServer

_REFRESHED = (
    DriveObject.STATUSWORD,
    DriveObject.MODES_OF_OPERATION_DISPLAY,
    DriveObject.POSITION_ACTUAL,
    DriveObject.ERROR_CODE,
)


_PROFILE_OBJECTS = (
    DriveObject.PROFILE_VELOCITY,
    DriveObject.PROFILE_ACCELERATION,
    DriveObject.PROFILE_DECELERATION,
    DriveObject.TARGET_VELOCITY,
)
"""Profile position / velocity objects a map may place (applied before the target and
the controlword of the same write)."""

_HOMING_FIELDS = {
    DriveObject.HOMING_METHOD: "method",
    DriveObject.HOMING_SPEED_SWITCH: "switch_speed_counts_s",
    DriveObject.HOMING_SPEED_ZERO: "zero_speed_counts_s",
    DriveObject.HOMING_ACCELERATION: "acceleration_counts_s2",
    DriveObject.HOME_OFFSET: "home_offset_counts",
}
_HOMING_OBJECTS = tuple(_HOMING_FIELDS)
"""Homing objects a map may place (the drive model's homing parameters)."""

WRITE_LOG_LENGTH = 1000
"""Writes kept in :attr:`SimulatedModbusDrives.write_log`."""


@dataclass
class _SimDrive:
    name: str
    device_id: int
    reg_map: DriveRegisterMap
    model: Cia402DriveModel
    image: RegisterImage
    server: ThreadedModbusServer


class SimulatedModbusDrives:
    """Drives of a ``modbus_drives`` device served by pymodbus on ``host``.

    Parameters
    ----------
    settings
        The device's settings, register maps already resolved to mappings.
    host
        Interface to bind.
    port
        Port of the shared server (0: a free one), when ``port_per_drive`` is False.
    port_per_drive
        One server (and port, free ones) per drive instead of one server with one
        device id per drive.
    limits
        Motion limits of every drive model.
    name
        Device name (for the settings check).
    home_switches
        Drive name -> the edge (counts at start) of its winch's home switch, active
        above it (homing mode 6, methods 19 and 20).

    Raises
    ------
    ValueError
        When drives sharing a server have the same device id.
    """

    def __init__(
        self,
        settings: Mapping[str, Any],
        host: str = "127.0.0.1",
        port: int = 0,
        port_per_drive: bool = False,
        limits: DriveLimits | None = None,
        name: str = "drives",
        home_switches: Mapping[str, float] | None = None,
    ) -> None:
        resolved = ModbusDrives.resolved(name, settings)
        self.settings = resolved
        self.host = host
        self._lock = threading.RLock()
        self.drives: dict[str, _SimDrive] = {}
        shared: dict[int, RegisterImage] = {}
        self._by_key: dict[tuple[int, int], _SimDrive] = {}
        self.write_log: list[tuple[str, int, tuple[int, ...]]] = []
        """Last writes received: ``(drive, address, registers)``, oldest first."""
        shared_server = (
            None
            if port_per_drive
            else ThreadedModbusServer(shared, host, port, functools.partial(self._on_write, 0))
        )
        for index, (drive_name, spec) in enumerate(resolved["drives"].items(), start=1):
            raw_map = spec.get("register_map") or resolved["register_map"]
            reg_map = DriveRegisterMap(raw_map)
            device_id = int(spec["device_id"])
            image = RegisterImage(reg_map.spans())
            if shared_server is None:
                key = index
                hook = functools.partial(self._on_write, key)
                server = ThreadedModbusServer({device_id: image}, host, 0, hook)
            else:
                if device_id in shared:
                    raise ValueError(
                        f"drives.{drive_name}.device_id: {device_id} is already used on the "
                        "shared server; give distinct ids or port_per_drive=True"
                    )
                key = 0
                shared[device_id] = image
                server = shared_server
            edge = (home_switches or {}).get(str(drive_name))
            model = Cia402DriveModel(DriveLimits(**(limits.__dict__ if limits else {})),
                                     home_switch=None if edge is None else HomeSwitch(edge))
            drive = _SimDrive(str(drive_name), device_id, reg_map, model, image, server)
            self.drives[str(drive_name)] = drive
            self._by_key[(key, device_id)] = drive
        self._servers = list({id(d.server): d.server for d in self.drives.values()}.values())
        for drive in self.drives.values():
            self._refresh(drive)

    # -- lifecycle ---------------------------------------------------------------

    def start(self) -> dict[str, int]:
        """Listen; returns drive name -> bound port."""
        try:
            for server in self._servers:
                server.start()
        except Exception:
            self.stop()
            raise
        return self.ports()

    def stop(self) -> None:
        """Close every socket and stop the server threads (idempotent)."""
        for server in self._servers:
            server.stop()

    def __enter__(self) -> SimulatedModbusDrives:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def ports(self) -> dict[str, int]:
        """Drive name -> TCP port it is served on."""
        return {name: d.server.port for name, d in self.drives.items()}

    def master_settings(self) -> dict[str, Any]:
        """The device settings with every drive's host and port pointing here."""
        out = dict(self.settings)
        out["drives"] = {
            name: {**self.settings["drives"][name], "host": self.host, "port": d.server.port}
            for name, d in self.drives.items()
        }
        return out

    # -- time --------------------------------------------------------------------

    def step(self, dt_s: float) -> None:
        """Advance every drive model by ``dt_s`` (s) and refresh the served registers."""
        with self._lock:
            for drive in self.drives.values():
                drive.model.advance(dt_s)
                self._refresh(drive)

    def positions_counts(self) -> np.ndarray:
        """True positions of the drives, int64 ``(n_drives,)``, in drive order (counts)."""
        with self._lock:
            return np.array(
                [d.model.position_actual_counts for d in self.drives.values()], dtype=np.int64
            )

    def model(self, drive: str) -> Cia402DriveModel:
        """The model of one drive (for inspection; change it only between steps)."""
        return self.drives[drive].model

    # -- fault injection -----------------------------------------------------------

    def go_silent(self, drive: str, silent: bool = True) -> None:
        """Stop answering requests to ``drive`` (the master times out)."""
        d = self.drives[drive]
        d.server.set_silent(d.device_id, silent)

    def answer_exception(self, drive: str, code: int | None = 4) -> None:
        """Answer every request to ``drive`` with exception ``code`` (None: normal)."""
        d = self.drives[drive]
        d.server.set_exception(d.device_id, code)

    def refuse_enable(self, drive: str, refuse: bool = True) -> None:
        """Make ``drive`` ignore the commands that lead to OPERATION_ENABLED."""
        with self._lock:
            self.drives[drive].model.refuse_enable = refuse

    def inject_fault(self, drive: str, error_code: int = 0x2310) -> None:
        """Start the fault reaction of ``drive`` with ``error_code`` (0x603F)."""
        with self._lock:
            d = self.drives[drive]
            d.model.inject_fault(error_code)
            self._refresh(d)

    def inject_following_error(self, drive: str) -> None:
        """Make the next step of ``drive`` detect a following error."""
        with self._lock:
            self.drives[drive].model.inject_following_error()

    def restart(self, drive: str) -> None:
        """Close and reopen the listening socket serving ``drive`` (drops connections)."""
        self.drives[drive].server.restart()

    # -- server thread -------------------------------------------------------------

    def _on_write(self, key: int, device_id: int, address: int, registers: np.ndarray) -> None:
        drive = self._by_key.get((key, device_id))
        if drive is not None:
            with self._lock:
                self.write_log.append((drive.name, address, tuple(int(r) for r in registers)))
                del self.write_log[:-WRITE_LOG_LENGTH]
                self._apply_write(drive, address, registers)

    def _apply_write(self, drive: _SimDrive, address: int, registers: np.ndarray) -> bool:
        end = address + registers.size
        touched = False
        values: dict[DriveObject, int] = {}
        for obj in (
            DriveObject.TARGET_POSITION,
            DriveObject.MODES_OF_OPERATION,
            DriveObject.CONTROLWORD,
            *_PROFILE_OBJECTS,
            *_HOMING_OBJECTS,
        ):
            slot = drive.reg_map.slot(obj)
            if slot is None or slot.address < address or slot.address + slot.registers > end:
                continue
            offset = slot.address - address
            values[obj] = slot.decode(registers[offset : offset + slot.registers])
        model = drive.model
        profile = model.profile
        for obj in _PROFILE_OBJECTS:
            if obj in values:
                touched = True
                if obj is DriveObject.TARGET_VELOCITY:
                    model.set_target_velocity(values[obj])
                elif obj is DriveObject.PROFILE_VELOCITY:
                    profile.profile_velocity_counts_s = float(values[obj])
                elif obj is DriveObject.PROFILE_ACCELERATION:
                    profile.acceleration_counts_s2 = float(values[obj])
                else:
                    profile.deceleration_counts_s2 = float(values[obj])
        homing = model.homing.parameters
        for obj in _HOMING_OBJECTS:
            if obj in values:
                touched = True
                setattr(homing, _HOMING_FIELDS[obj], values[obj])
        if DriveObject.TARGET_POSITION in values:
            model.set_target(values[DriveObject.TARGET_POSITION])
            touched = True
        if DriveObject.MODES_OF_OPERATION in values:
            model.set_mode(values[DriveObject.MODES_OF_OPERATION])
            touched = True
        if DriveObject.CONTROLWORD in values:
            model.apply_controlword(values[DriveObject.CONTROLWORD])
            touched = True
        if touched:
            self._refresh(drive)
        return touched

    def _refresh(self, drive: _SimDrive) -> None:
        model = drive.model
        current = {
            DriveObject.STATUSWORD: model.statusword(),
            DriveObject.MODES_OF_OPERATION_DISPLAY: model.mode_display,
            DriveObject.POSITION_ACTUAL: model.position_actual_counts,
            DriveObject.ERROR_CODE: model.error_code,
        }
        for obj in _REFRESHED:
            slot = drive.reg_map.slot(obj)
            if slot is None:
                continue
            lo, hi = slot.data_type.integer_range
            drive.image.write(slot.address, slot.encode(min(max(current[obj], lo), hi)))


def run_drive_simulator(
    settings: Mapping[str, Any],
    host: str,
    port: int,
    stop_event: threading.Event,
    period_ms: float = 10.0,
    port_per_drive: bool = False,
) -> None:
    """Serve the drives until ``stop_event`` is set, advancing them in real time.

    Parameters
    ----------
    settings
        The project's ``modbus_drives`` device settings (maps resolved).
    host, port
        Where to listen (one server; port 0 picks a free one, printed at start).
    stop_event
        Set by the caller to stop.
    period_ms
        Model step (ms of real time).
    port_per_drive
        One server per drive on free ports instead.
    """
    sim = SimulatedModbusDrives(settings, host, port, port_per_drive)
    sim.start()
    for name, p in sim.ports().items():
        print(f"simulated drive {name}: {host}:{p} id {sim.drives[name].device_id}", flush=True)
    period_s = period_ms / 1000.0
    next_s = time.monotonic()
    try:
        while not stop_event.is_set():
            sim.step(period_s)
            next_s += period_s
            stop_event.wait(max(next_s - time.monotonic(), 0.0))
    finally:
        sim.stop()
