"""The whole simulated machine for end-to-end tests: project, virtual clock, simulators,
physics twin and PLC, wired as ``plc run`` wires them (tools/run/session.py).

Every run is on the virtual clock, with the shipped project unchanged unless a test
passes overrides. (On the virtual clock a watchdog trip is only a WARNING, since
execution is still timed on the loaded host, so a run's outcome does not depend on it.)
"""

from __future__ import annotations

import logging
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from io_config.builder import make_clock
from runtime.faults import Fault, Severity
from runtime.plc import Plc, PlcState
from tools.run.project_loading import load
from tools.sim.canopen_drive import SimulatedCanopenDrives
from tools.sim.modbus_drive import SimulatedModbusDrives
from tools.simulation.machine import SimulatedMachine

ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = ROOT / "io_config"
CAPSULE = CONFIG_DIR / "capsule_tracking.yaml"
CAPSULE_MODBUS = CONFIG_DIR / "capsule_tracking_modbus.yaml"
CAPSULE_HW = CONFIG_DIR / "capsule_tracking_hw.yaml"
DEMO = CONFIG_DIR / "demo_standard_blocks.yaml"
SHIPPED = (DEMO, CAPSULE, CAPSULE_MODBUS, CAPSULE_HW)

CYCLE_S = 0.01
"""Interval of the capsule task (s)."""

CHANNELS = 25
"""Hall sensors of the array."""

WINCHES = ("winch1", "winch2", "winch3", "winch4")

INT16_MAX = 32767


@dataclass
class Rig:
    """A started machine and its PLC (use :func:`machine_rig`)."""

    machine: SimulatedMachine
    plc: Plc

    @property
    def cycles(self) -> int:
        """Cycles of the capsule task so far."""
        return self.plc.tasks[0].cycles

    def step(self, n: int = 1) -> None:
        """Run ``n`` cycles, one ``plc.run`` each (each run resumes the last one)."""
        for _ in range(n):
            self.plc.run(CYCLE_S)

    def cycles_until(self, predicate: Callable[[], bool], max_cycles: int) -> int | None:
        """Run cycle by cycle until ``predicate()``; the cycles it took, None if never."""
        for k in range(1, max_cycles + 1):
            self.step()
            if predicate():
                return k
        return None

    def canopen_drives(self) -> SimulatedCanopenDrives:
        """The simulated CANopen drives (CANopen projects)."""
        sim = self.machine.drive_sims[0]
        assert isinstance(sim, SimulatedCanopenDrives), type(sim)
        return sim

    def modbus_drives(self) -> SimulatedModbusDrives:
        """The simulated Modbus TCP drives (the Modbus-drives project)."""
        sim = self.machine.drive_sims[0]
        assert isinstance(sim, SimulatedModbusDrives), type(sim)
        return sim

    def value(self, name: str) -> Any:
        """Present value of a process-image variable."""
        return self.plc.image[name].value

    def drive_states(self) -> dict[str, str]:
        """CiA 402 state of each drive as the master sees it."""
        drives = self.plc.status()["devices"]["drives"]["drives"]
        return {name: str(d["state"]) for name, d in drives.items()}

    def errors(self) -> list[Fault]:
        """Every ERROR fault so far."""
        return [f for f in self.plc.faults if f.severity is Severity.ERROR]

    def codes(self, severity: Severity | None = None) -> set[str]:
        """Codes of the faults so far (of one severity, or all)."""
        return {f.code for f in self.plc.faults if severity is None or f.severity is severity}

    def state(self) -> PlcState:
        """Present PLC state (a call, so that type checkers do not narrow it)."""
        return self.plc.state

    def in_error(self) -> bool:
        """The PLC is in its safe state."""
        return self.plc.state is PlcState.ERROR

    def adc_counts(self) -> np.ndarray:
        """The counts the simulated module serves now, int16 ``(25,)``."""
        regs = np.asarray(self.machine.adc_sim.registers(), dtype=np.uint16)
        return regs.view(np.int16).copy()

    def saturate(self, channels: Sequence[int]) -> Callable[[float], None]:
        """Make ``channels`` read +32767 from now on: an input hook that runs after the
        twin's step has loaded the module (remove it to end the saturation)."""

        def hook(now_s: float) -> None:
            counts = self.adc_counts()
            counts[list(channels)] = INT16_MAX
            self.machine.adc_sim.set_counts(counts)

        self.plc.tasks[0].input_hooks.append(hook)
        return hook


@contextmanager
def machine_rig(config: Path = CAPSULE, scenario: str | None = None,
                overrides: Sequence[str] = ()) -> Iterator[Rig]:
    """Load, start the simulators, build and attach the PLC; stop everything after."""
    # pymodbus logs every timeout of an injected fault; the PLC reports them as faults.
    logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
    project = load(str(config), list(overrides))
    clock = make_clock(project, virtual=True)
    machine = SimulatedMachine.from_project(project, scenario, clock)
    assert machine is not None, f"{config} has no simulation section"
    plc: Plc | None = None
    try:
        machine.start()
        plc = machine.build_plc()
        machine.attach(plc)
        yield Rig(machine, plc)
    finally:
        if plc is not None:
            plc.close()
        machine.stop()


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def cycling_machine(project: Any, scenario: str) -> Iterator[tuple[Plc, threading.Thread]]:
    """A loaded project's PLC on its simulated machine, started and cycling on a thread
    of its own (for servers tested beside it); stopped, joined and closed on leaving,
    and a failure of the cycle thread fails the test."""
    machine = SimulatedMachine.from_project(project, scenario, make_clock(project, True))
    assert machine is not None
    plc: Plc | None = None
    thread: threading.Thread | None = None
    errors: list[BaseException] = []
    machine.start()
    try:
        plc = machine.build_plc()
        machine.attach(plc)
        # Opened here, not in the cycle thread, so every bus and thread exists before
        # the first test's leak check takes its inventory.
        plc.open()
        # run() autostarts only when it opens the PLC itself; start at the first cycle.
        plc.command("start")
        running = plc

        def cycle() -> None:
            try:
                running.run(None)
            except BaseException as err:  # reported on leaving
                errors.append(err)

        thread = threading.Thread(target=cycle, name="plc-cycle", daemon=True)
        thread.start()
        yield plc, thread
    finally:
        if plc is not None:
            plc.request_stop()
        if thread is not None:
            thread.join(30.0)
            assert not thread.is_alive(), "the PLC cycle thread did not stop"
        if plc is not None:
            plc.close()
        machine.stop()
    assert not errors, f"the PLC cycle thread failed: {errors!r}"
