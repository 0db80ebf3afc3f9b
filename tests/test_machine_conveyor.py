"""The conveyor demo end to end on the virtual clock: a CiA 401 panel (CANopen, virtual
bus), a Modbus TCP I/O coupler on 127.0.0.1 with the belt behind it, and the IEC
standard blocks of io_config/conveyor_demo.yaml; faults of each device reported."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from canopen_rig import unique_channel
from machine_rig import CONFIG_DIR, free_tcp_port

from io_config.builder import build_plc, make_clock
from runtime.faults import Severity
from runtime.plc import Plc, PlcState
from runtime.process_image import Quality
from tools.cli import main
from tools.run.project_loading import load
from tools.sim.canopen_drive import SimulatedCanopenDrives
from tools.sim.conveyor_plant import ConveyorPlant
from tools.sim.modbus_coupler import SimulatedIoCoupler

CONVEYOR = CONFIG_DIR / "conveyor_demo.yaml"
PANEL = 10
START, STOP = 0x01, 0x02


@dataclass
class Cell:
    plc: Plc
    panel: SimulatedCanopenDrives
    coupler: SimulatedIoCoupler
    plant: ConveyorPlant

    def press(self, buttons: int, cycles: int = 3) -> None:
        self.panel.set_object(PANEL, 0x6000, 1, buttons)
        self.run(cycles * 0.01)
        self.panel.set_object(PANEL, 0x6000, 1, 0)
        self.run(0.03)

    def run(self, seconds: float) -> None:
        self.plc.run(seconds)

    def value(self, name: str) -> Any:
        return self.plc.image[name].value

    def lamps(self) -> int:
        return self.panel.object_value(PANEL, 0x6200, 1)

    def errors(self) -> list[str]:
        return [f.code for f in self.plc.faults if f.severity is Severity.ERROR]


@contextmanager
def cell() -> Iterator[Cell]:
    logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
    channel = unique_channel("conv")
    coupler = SimulatedIoCoupler((1,))
    project = load(str(CONVEYOR), [f"devices.coupler.port={coupler.port}",
                                   f"devices.panel.channel={channel}",
                                   "devices.coupler.timeout_ms=500"])
    panel = SimulatedCanopenDrives.from_settings(project.devices["panel"].settings)
    plant = ConveyorPlant(coupler)
    plc: Plc | None = None
    try:
        panel.start()
        plc = build_plc(project, make_clock(project, virtual=True))
        plc.tasks[0].input_hooks.append(plant.step)
        yield Cell(plc, panel, coupler, plant)
    finally:
        if plc is not None:
            plc.close()
        panel.stop()
        coupler.close()


def test_start_runs_the_belt_counts_boxes_and_stop_stops_it() -> None:
    with cell() as c:
        c.run(0.2)
        assert c.plc.state is PlcState.RUN, c.plc.faults
        assert not bool(c.value("coupler.motor"))
        c.press(START)
        assert bool(c.value("coupler.motor"))
        assert c.coupler.units[1].coils[0] is True  # the contactor on the wire
        c.run(12.0)
        assert c.lamps() & 0x01  # run lamp on the panel's output group
        assert c.plant.delivered >= 3
        assert int(c.value("box_count")) == c.plant.delivered
        assert abs(float(c.value("coupler.motor_current")) - 2.5) < 1e-9
        c.press(STOP)
        assert not bool(c.value("coupler.motor")) and c.coupler.units[1].coils[0] is False
        delivered = c.plant.delivered
        c.run(2.0)
        assert c.plant.delivered == delivered  # the belt stands
        assert not c.lamps() & 0x01
        assert not c.errors(), c.plc.faults
        status = c.plc.status()["devices"]
        assert status["panel"]["nodes"]["panel"]["node_state"] == "operational"
        assert status["coupler"]["blocks"]["eyes"]["quality"] == "GOOD"


def test_jam_sounds_the_horn_until_the_next_start() -> None:
    with cell() as c:
        c.run(0.1)
        c.press(START)
        c.plant.jam()
        c.run(1.0)
        assert not bool(c.value("coupler.horn"))  # not yet 2 s
        c.run(1.5)
        assert bool(c.value("coupler.horn")) and c.coupler.units[1].coils[1] is True
        assert c.lamps() & 0x02  # jam lamp
        assert abs(float(c.value("coupler.motor_current")) - 4.0) < 1e-9
        c.plant.jam(False)
        c.run(0.5)
        c.press(START)
        assert not bool(c.value("coupler.horn"))


def test_lost_panel_and_lost_coupler_are_faults() -> None:
    with cell() as c:
        c.run(0.2)
        c.panel.go_silent(PANEL)
        c.run(0.1)
        assert "heartbeat_lost" in c.errors() or "pdo_timeout" in c.errors()
        assert c.plc.image["panel.panel.start_button"].quality is Quality.BAD
        assert c.plc.state is PlcState.ERROR
    with cell() as c:
        c.run(0.2)
        c.coupler.silent.add(1)  # the coupler stops answering
        # On the virtual clock each cycle waits the silent unit's timeout (500 ms of
        # real time here): step only until the fault, at most 0.3 s of machine time.
        for _ in range(30):
            c.run(0.01)
            if "modbus_timeout" in c.errors():
                break
        assert "modbus_timeout" in c.errors()
        assert c.plc.image["coupler.entry_eye"].quality is Quality.BAD
        assert c.plc.state is PlcState.ERROR


def test_plc_run_serves_the_devices_and_the_scripted_operator(tmp_path: Path) -> None:
    report = tmp_path / "run.json"
    port = free_tcp_port()
    code = main(["run", str(CONVEYOR), "--virtual-time", "--duration", "8", "--no-hmi",
                 "--quiet", "--report", str(report),
                 "--set", f"devices.coupler.port={port}",
                 "--set", f"devices.panel.channel={unique_channel('run')}",
                 "--set", "modbus_server.port=0"])
    assert code == 0
    data = json.loads(report.read_text())
    assert data["plc_state"] == "RUN" and data["faults"] == []
    # The scripted start at 0.5 s ran the belt: the motor coil was written on change.
    blocks = data["devices"]["coupler"]["blocks"]
    assert blocks["actuators"]["exchanges"] >= 2 and blocks["eyes"]["quality"] == "GOOD"
    assert data["devices"]["panel"]["nodes"]["panel"]["node_state"] == "operational"


def _variant(tmp_path: Path, old: str, new: str, extra: str = "") -> str:
    """A copy of the conveyor demo with one change (its EDS path made absolute)."""
    text = CONVEYOR.read_text().replace("eds: eds/", f"eds: {CONFIG_DIR}/eds/")
    assert old in text
    path = tmp_path / "variant.yaml"
    path.write_text(text.replace(old, new) + extra)
    return str(path)


def test_validate_refuses_a_device_simulation_that_does_not_fit(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Found when the simulation is built, before any simulator starts: plc validate too.
    assert main(["validate", str(CONVEYOR), "--set", "device_simulation.plant.device=panel"]
                ) == 2
    assert "device_simulation.plant.device: expected a modbus device, found 'panel'" in \
        capsys.readouterr().err
    bad_object = _variant(tmp_path, 'object: "0x6000.1", value: 1', 'object: "start", value: 1')
    assert main(["validate", bad_object]) == 2
    assert "device_simulation.operator: expected an object as '0x6000.1', found 'start'" \
        in capsys.readouterr().err


def test_one_simulation_per_project(tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    both = _variant(tmp_path, "device_simulation:", "device_simulation:",
                    "\nsimulation: {enabled: true}\n")
    assert main(["validate", both]) == 2
    assert "enables both simulation and device_simulation" in capsys.readouterr().err
    assert main(["validate", both, "--set", "device_simulation.enabled=false"]) == 2
    assert "both" not in capsys.readouterr().err  # the capsule machine's own complaint
