"""Simulated generic devices in-process: the ``device_simulation`` section.

Every ``canopen`` device's nodes (CiA 402 drives, CiA 401 I/O modules) are served on
the device's own bus and every ``modbus`` device by a simulated I/O coupler on its
host at a port the OS assigns (passed to the PLC's driver, as the capsule machine
does, so that runs side by side never meet on a port), every ``modbus_drives``
device's CiA 402 drives by simulated Modbus drives (also on OS-assigned ports,
advanced by the cycle time at the start of every cycle of the device's task, as the
capsule machine steps them); an optional plant (the
conveyor belt) stands behind a coupler, and a scripted operator sets node objects at
given times (buttons of a panel), scripted drive faults start a drive's fault
reaction at given times (``drive_faults``), and a CANopen drive's winch may have a
home switch (``home_switches``, for the drive's own homing). The PLC reaches them
only through its drivers, as it would real devices. Started by every command through
:mod:`tools.simulation.project_simulation`.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

from io_config.builder import build_plc
from io_config.project import Project
from io_config.section_settings import setting
from runtime.clock import Clock
from runtime.errors import ConfigError
from runtime.plc import Plc
from tools.sim.answer_wait import wait_for_simulated_answers
from tools.sim.canopen_drive import SimulatedCanopenDrives
from tools.sim.conveyor_plant import ConveyorPlant
from tools.sim.modbus_coupler import SimulatedIoCoupler
from tools.sim.modbus_drive import SimulatedModbusDrives
from tools.simulation.schema import DEVICE_SIMULATION_SCHEMA


@dataclass(frozen=True)
class _Step:
    """One scripted operator action, checked against the project at construction."""

    at_s: float
    device: str
    node_id: int
    index: int
    subindex: int
    value: int


@dataclass(frozen=True)
class _DriveFault:
    """One scripted drive fault, checked against the project at construction."""

    at_s: float
    device: str
    drive: str
    node_id: int
    """The drive's node id (CANopen; 0 on Modbus)."""
    error_code: int


class DeviceSimulation:
    """The simulators of a project's generic devices (see the module docstring).

    Parameters
    ----------
    project
        The validated project (not changed: :attr:`device_settings` points the PLC's
        drivers at the simulators).
    clock
        The PLC's clock.

    Raises
    ------
    ConfigError
        The plant, an operator step or a drive fault names a device of the wrong
        kind, an operator step's object is not ``0xINDEX.SUB``, or a drive fault
        names a drive its device does not have.
    """

    def __init__(self, project: Project, clock: Clock) -> None:
        self.project = project
        self.clock = clock
        self.section = project.section("device_simulation")
        self.canopen: dict[str, SimulatedCanopenDrives] = {}
        self.couplers: dict[str, SimulatedIoCoupler] = {}
        self.modbus_drives: dict[str, SimulatedModbusDrives] = {}
        """The simulated Modbus drives of each ``modbus_drives`` device."""
        self.plant: ConveyorPlant | None = None
        self.device_settings: dict[str, dict[str, Any]] = {}
        """Per device, the settings that reach the simulators (the couplers'
        OS-assigned ports); the validated project is not changed."""
        self.threads: list[threading.Thread] = []
        """The simulators' threads (known once :meth:`start` returned)."""
        self.steps_done = 0
        """Operator steps applied so far."""
        self._plant_device = self._checked_plant_device()
        self._script = self._checked_script()
        self._steps: list[_Step] = []
        self._fault_script = self._checked_drive_faults()
        self._home_switches = self._checked_home_switches()
        self._faults: list[_DriveFault] = []
        self.faults_done = 0
        """Scripted drive faults injected so far."""

    @classmethod
    def from_project(cls, project: Project, clock: Clock) -> DeviceSimulation | None:
        """The simulation of a project with an enabled ``device_simulation`` section."""
        return cls(project, clock) if cls.enabled_in(project) else None

    @staticmethod
    def enabled_in(project: Project) -> bool:
        """Whether the project has an enabled ``device_simulation:`` section."""
        section = project.section("device_simulation")
        return bool(section) and bool(setting(section, DEVICE_SIMULATION_SCHEMA, "enabled"))

    def _kind(self, name: str) -> str | None:
        dev = self.project.devices.get(name)
        return None if dev is None else dev.driver.kind

    def _checked_plant_device(self) -> str | None:
        plant = self.section.get("plant")
        # The schema pass fills an absent plant with its defaults (a kind, no device):
        # a section without a plant must not be taken for one.
        if not plant or plant.get("device") is None:
            return None
        name = str(plant["device"])
        if self._kind(name) != "modbus":
            raise ConfigError([f"{self.project.path}:1:1: device_simulation.plant.device: "
                               f"expected a modbus device, found {name!r}"])
        return name

    def _checked_script(self) -> list[_Step]:
        steps = []
        for step in self.section.get("operator") or []:
            name = str(step["device"])
            if self._kind(name) != "canopen":
                raise ConfigError([f"{self.project.path}:1:1: device_simulation.operator: "
                                   f"expected a canopen device, found {name!r}"])
            index, _, sub = str(step["object"]).partition(".")
            try:
                address = int(index, 16), int(sub or "0", 0)
            except ValueError:
                raise ConfigError([f"{self.project.path}:1:1: device_simulation.operator: "
                                   f"expected an object as '0x6000.1', found "
                                   f"{step['object']!r}"]) from None
            steps.append(_Step(float(step["at_s"]), name, int(step["node_id"]), *address,
                               int(step["value"])))
        return sorted(steps, key=lambda s: s.at_s)

    def _checked_drive_faults(self) -> list[_DriveFault]:
        faults = []
        diag = self.project.diagnostics
        for k, step in enumerate(self.section.get("drive_faults") or []):
            name, drive = str(step["device"]), str(step["drive"])
            kind = self._kind(name)
            path = ("device_simulation", "drive_faults", k)
            if kind not in ("canopen", "modbus_drives"):
                loc = diag.locate((*path, "device"))
                raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: "
                                   f"device_simulation.drive_faults[{k}].device: expected a "
                                   f"canopen or modbus_drives device, found {name!r}"])
            drives = self.project.devices[name].settings.get("drives") or {}
            spec = drives.get(drive)
            if not isinstance(spec, dict):
                loc = diag.locate((*path, "drive"))
                raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: "
                                   f"device_simulation.drive_faults[{k}].drive: device "
                                   f"{name!r} has no drive {drive!r} (its drives: "
                                   f"{', '.join(sorted(drives)) or 'none'})"])
            node_id = int(spec.get("node_id", 0)) if kind == "canopen" else 0
            faults.append(_DriveFault(float(step["at_s"]), name, drive, node_id,
                                      int(step["error_code"])))
        return sorted(faults, key=lambda f: f.at_s)

    def _checked_home_switches(self) -> dict[str, dict[str, float]]:
        """Device -> drive -> switch edge (counts)."""
        out: dict[str, dict[str, float]] = {}
        diag = self.project.diagnostics
        for k, item in enumerate(self.section.get("home_switches") or []):
            name, drive = str(item["device"]), str(item["drive"])
            path = ("device_simulation", "home_switches", k)
            if self._kind(name) != "canopen":
                loc = diag.locate((*path, "device"))
                raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: "
                                   f"device_simulation.home_switches[{k}].device: expected "
                                   f"a canopen device, found {name!r}"])
            drives = self.project.devices[name].settings.get("drives") or {}
            if drive not in drives:
                loc = diag.locate((*path, "drive"))
                raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: "
                                   f"device_simulation.home_switches[{k}].drive: device "
                                   f"{name!r} has no drive {drive!r} (its drives: "
                                   f"{', '.join(sorted(drives)) or 'none'})"])
            out.setdefault(name, {})[drive] = float(item["edge_counts"])
        return out

    def start(self) -> None:
        """Start every simulator before the PLC opens its devices."""
        before = set(threading.enumerate())
        try:
            for name, dev in self.project.devices.items():
                if dev.driver.kind == "canopen":
                    sim = SimulatedCanopenDrives.from_settings(
                        dev.settings, home_switches=self._home_switches.get(name))
                    sim.start()
                    self.canopen[name] = sim
                elif dev.driver.kind == "modbus":
                    coupler = SimulatedIoCoupler.for_settings(
                        dev.settings, str(dev.settings.get("host", "127.0.0.1")), 0)
                    self.couplers[name] = coupler
                    self.device_settings[name] = {"port": coupler.port}
                elif dev.driver.kind == "modbus_drives":
                    drives = SimulatedModbusDrives(dev.settings, "127.0.0.1", 0, name=name)
                    self.modbus_drives[name] = drives
                    drives.start()
                    self.device_settings[name] = drives.master_settings()
        except BaseException:
            self.stop()
            raise
        finally:
            self.threads = [t for t in threading.enumerate() if t not in before]
        if self._plant_device is not None:
            self.plant = ConveyorPlant(self.couplers[self._plant_device])
        self._steps = list(self._script)
        self.steps_done = 0
        self._faults = list(self._fault_script)
        self.faults_done = 0

    def build_plc(self) -> Plc:
        """The project's PLC, its devices pointed at the simulators (after :meth:`start`)."""
        return build_plc(self.project, self.clock, self.device_settings)

    def attach(self, plc: Plc, capture_baseline: bool = True) -> None:
        """Step the plant and the operator at the start of every cycle of the first task.

        ``capture_baseline`` is the capsule machine's (no baseline here).
        """
        # The simulators stand in for devices with processors of their own (see
        # SimulatedMachine.attach).
        plc.add_realtime_threads(self.threads)
        wait_for_simulated_answers(plc)
        plc.tasks[0].input_hooks.append(self._step)
        for name, drives in self.modbus_drives.items():
            task = next((t for t in plc.tasks if any(d.name == name for d in t.drivers)),
                        plc.tasks[0])
            task.input_hooks.append(_DriveStepper(drives).step)

    def _step(self, now_s: float) -> None:
        while self._steps and self._steps[0].at_s <= now_s + 1e-9:
            s = self._steps.pop(0)
            self.canopen[s.device].set_object(s.node_id, s.index, s.subindex, s.value)
            self.steps_done += 1
        while self._faults and self._faults[0].at_s <= now_s + 1e-9:
            f = self._faults.pop(0)
            if f.device in self.canopen:
                self.canopen[f.device].inject_emcy(f.node_id, f.error_code)
            else:
                self.modbus_drives[f.device].inject_fault(f.drive, f.error_code)
            self.faults_done += 1
        if self.plant is not None:
            self.plant.step(now_s)

    def report(self) -> dict[str, Any]:
        """The operator steps applied and, with a plant, the boxes it delivered."""
        part: dict[str, Any] = {"operator_steps": self.steps_done}
        if self._fault_script:
            part["drive_faults"] = self.faults_done
        if self.plant is not None:
            part["plant"] = {"kind": "conveyor", "delivered": self.plant.delivered}
        return {"device_simulation": part}

    def stop(self) -> None:
        """Stop every simulator (idempotent)."""
        for sim in self.canopen.values():
            sim.stop()
        for coupler in self.couplers.values():
            coupler.close()
        for drives in self.modbus_drives.values():
            drives.stop()
        self.canopen.clear()
        self.couplers.clear()
        self.modbus_drives.clear()


class _DriveStepper:
    """Advances simulated Modbus drives by the time between two cycles of their task
    (input hook: before the latch, when no exchange is in flight)."""

    def __init__(self, drives: SimulatedModbusDrives) -> None:
        self.drives = drives
        self._last_s: float | None = None

    def step(self, now_s: float) -> None:
        """Advance the drives to ``now_s`` (s of PLC time)."""
        last, self._last_s = self._last_s, now_s
        if last is not None and now_s > last:
            self.drives.step(now_s - last)
