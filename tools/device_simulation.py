"""Simulated generic devices in-process for ``plc run``: the ``device_simulation`` section.

Every ``canopen`` device's nodes (CiA 402 drives, CiA 401 I/O modules) are served on
the device's own bus and every ``modbus`` device by a simulated I/O coupler at its
host and port; an optional plant (the conveyor belt) stands behind a coupler, and a
scripted operator sets node objects at given times (buttons of a panel). The PLC
reaches them only through its drivers, as it would real devices.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from io_config.project import Project
from runtime.errors import AddressInUse, ConfigError, is_address_in_use
from runtime.plc import Plc
from runtime.schema import ListOf, Record, Scalar
from tools.sim.answer_wait import wait_for_simulated_answers
from tools.sim.canopen_drive import SimulatedCanopenDrives
from tools.sim.conveyor_plant import ConveyorPlant
from tools.sim.modbus_coupler import SimulatedIoCoupler

OPERATOR_STEP = Record(
    {
        "at_s": Scalar("float", minimum=0.0, doc="PLC time of the action (s)"),
        "device": Scalar("str", doc="canopen device"),
        "node_id": Scalar("int", minimum=1, maximum=127),
        "object": Scalar("str", doc="'0x6000.1' style object of the node"),
        "value": Scalar("int"),
    },
    required=("at_s", "device", "node_id", "object", "value"),
)

DEVICE_SIMULATION_SCHEMA = Record(
    {
        "enabled": Scalar("bool", True),
        "plant": Record({"kind": Scalar("str", "conveyor", choices=("conveyor",)),
                         "device": Scalar("str", doc="modbus device the plant is wired to")},
                        required=("device",)),
        "operator": ListOf(OPERATOR_STEP, doc="scripted operator actions"),
    },
    doc="simulated generic devices started by plc run",
)


@dataclass
class _Step:
    at_s: float
    sim: SimulatedCanopenDrives
    node_id: int
    index: int
    subindex: int
    value: int


class DeviceSimulation:
    """The simulators of a project's generic devices (see the module docstring)."""

    def __init__(self, project: Project) -> None:
        self.project = project
        self.section = project.section("device_simulation")
        self.canopen: dict[str, SimulatedCanopenDrives] = {}
        self.couplers: dict[str, SimulatedIoCoupler] = {}
        self.plant: ConveyorPlant | None = None
        self._steps: list[_Step] = []
        self.threads: list[threading.Thread] = []
        """The simulators' threads (known once :meth:`start` returned)."""

    @classmethod
    def from_project(cls, project: Project) -> DeviceSimulation | None:
        """The simulation of a project with an enabled ``device_simulation`` section."""
        section = project.section("device_simulation")
        if not section or not section.get("enabled", True):
            return None
        return cls(project)

    def start(self) -> None:
        """Start every simulator before the PLC opens its devices."""
        before = set(threading.enumerate())
        try:
            for name, dev in self.project.devices.items():
                if dev.driver.kind == "canopen":
                    sim = SimulatedCanopenDrives.from_settings(dev.settings)
                    sim.start()
                    self.canopen[name] = sim
                elif dev.driver.kind == "modbus":
                    host = str(dev.settings.get("host", "127.0.0.1"))
                    port = int(dev.settings.get("port", 502))
                    try:
                        self.couplers[name] = SimulatedIoCoupler.for_settings(
                            dev.settings, host, port)
                    except OSError as err:
                        if not is_address_in_use(err):
                            raise
                        raise AddressInUse(
                            f"{host}:{port} is already in use (another plc run of this "
                            f"project, or another program?): the simulated Modbus device "
                            f"'{name}' (section device_simulation) wants it; move it with "
                            f"--set devices.{name}.port=PORT (the PLC's driver follows)"
                        ) from err
        except BaseException:
            self.stop()
            raise
        plant = self.section.get("plant")
        if plant:
            coupler = self.couplers.get(str(plant["device"]))
            if coupler is None:
                self.stop()
                raise ConfigError([f"{self.project.path}:1:1: device_simulation.plant.device: "
                                   f"expected a modbus device, found {plant['device']!r}"])
            self.plant = ConveyorPlant(coupler)
        for step in self.section.get("operator") or []:
            node_sim = self.canopen.get(str(step["device"]))
            if node_sim is None:
                self.stop()
                raise ConfigError([f"{self.project.path}:1:1: device_simulation.operator: "
                                   f"expected a canopen device, found {step['device']!r}"])
            index, _, sub = str(step["object"]).partition(".")
            self._steps.append(_Step(float(step["at_s"]), node_sim, int(step["node_id"]),
                                     int(index, 16), int(sub or "0", 0), int(step["value"])))
        self._steps.sort(key=lambda s: s.at_s)
        self.threads = [t for t in threading.enumerate() if t not in before]

    def attach(self, plc: Plc) -> None:
        """Step the plant and the operator at the start of every cycle of the first task."""
        # The simulators stand in for devices with processors of their own: on the real
        # clock they are scheduled like the cycle (as the capsule machine's are), so a
        # busy host does not make a device that would have answered look silent.
        plc.add_realtime_threads(self.threads)
        wait_for_simulated_answers(plc)
        plc.tasks[0].input_hooks.append(self._step)

    def _step(self, now_s: float) -> None:
        while self._steps and self._steps[0].at_s <= now_s + 1e-9:
            s = self._steps.pop(0)
            s.sim.set_object(s.node_id, s.index, s.subindex, s.value)
        if self.plant is not None:
            self.plant.step(now_s)

    def stop(self) -> None:
        """Stop every simulator (idempotent)."""
        for sim in self.canopen.values():
            sim.stop()
        for coupler in self.couplers.values():
            coupler.close()
        self.canopen.clear()
        self.couplers.clear()


@contextmanager
def started(sim: DeviceSimulation | None) -> Iterator[None]:
    """Run ``sim`` (when any) around a block; stopped after it, also on errors."""
    if sim is None:
        yield
        return
    sim.start()
    try:
        yield
    finally:
        sim.stop()
