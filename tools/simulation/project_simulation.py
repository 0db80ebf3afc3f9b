"""One way to simulate a project's devices, for every command and the pytest plugin.

A project says how its devices are simulated in one of two sections:

- ``simulation:``: the capsule machine, drive and ADC simulators with the physics
  twin and the run's accuracy score (:class:`tools.simulation.machine.SimulatedMachine`);
- ``device_simulation:``: generic devices, every CANopen node and Modbus coupler of
  the project with an optional plant and a scripted operator
  (:class:`tools.simulation.device_simulation.DeviceSimulation`).

:func:`simulation_of` picks the one the project asks for and :func:`running_plc`
runs a PLC with it, so that ``plc run``, ``plc check-cycle``, ``plc
check-determinism``, ``plc validate`` and the pytest plugin simulate a project the
same way, whichever section it has.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any, Protocol

from io_config.builder import build_plc
from io_config.project import Project
from runtime.clock import Clock
from runtime.errors import ConfigError
from runtime.plc import Plc


class ProjectSimulation(Protocol):
    """What every simulation of a project's devices offers the commands."""

    def start(self) -> None:
        """Start the simulators before the PLC opens its devices."""

    def build_plc(self) -> Plc:
        """The project's PLC, its devices pointed at the simulators (after start)."""

    def attach(self, plc: Plc, capture_baseline: bool = True) -> None:
        """Hook the simulation into the PLC's cycle (``capture_baseline``: capsule
        machine only, the ADC baseline taken without the magnet)."""

    def report(self) -> dict[str, Any]:
        """What the simulation adds to the run report."""

    def stop(self) -> None:
        """Stop the simulators (idempotent)."""


def simulation_of(project: Project, clock: Clock,
                  scenario: str | None = None) -> ProjectSimulation | None:
    """The simulation a project's enabled section asks for, or None (real devices).

    Parameters
    ----------
    project
        The validated project.
    clock
        The PLC's clock.
    scenario
        Scenario of the capsule machine; None takes the project's (not used by
        ``device_simulation``, which has none).

    Raises
    ------
    ConfigError
        Both sections are enabled (which one serves the devices would be a guess),
        or the enabled one refuses the project.
    """
    from tools.simulation.device_simulation import DeviceSimulation
    from tools.simulation.machine import SimulatedMachine

    if SimulatedMachine.enabled_in(project) and DeviceSimulation.enabled_in(project):
        raise ConfigError([f"{project.path}:1:1: device_simulation: the project enables "
                           "both simulation and device_simulation; enable one (set "
                           "device_simulation.enabled=false or simulation.enabled=false)"])
    machine = SimulatedMachine.from_project(project, scenario, clock)
    return machine if machine is not None else DeviceSimulation.from_project(project, clock)


@contextlib.contextmanager
def running_plc(project: Project, clock: Clock, simulation: ProjectSimulation | None,
                capture_baseline: bool = True) -> Iterator[Plc]:
    """The project's PLC with its simulation (if any) started and attached.

    The simulators start before the PLC is built (its drivers reach them at open);
    on leaving, the PLC closes (safe state, devices released) before the simulators
    stop, also on an exception or Ctrl-C.
    """
    plc: Plc | None = None
    try:
        if simulation is not None:
            simulation.start()
        plc = build_plc(project, clock) if simulation is None else simulation.build_plc()
        if simulation is not None:
            simulation.attach(plc, capture_baseline)
        yield plc
    finally:
        if plc is not None:
            plc.close()
        if simulation is not None:
            simulation.stop()
