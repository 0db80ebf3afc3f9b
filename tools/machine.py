"""The simulated machine: drive and ADC simulators plus the physics twin, in-process.

Started from a project's ``simulation:`` section by ``plc run`` and ``plc check-cycle``.
"""

from __future__ import annotations

from typing import Any

from io_config.project import Project
from runtime.clock import Clock
from runtime.plc import Plc


class SimulatedMachine:
    """Simulators and twin wired to one project (see :meth:`from_project`)."""

    def __init__(self, project: Project, scenario: str | None, clock: Clock) -> None:
        self.project = project
        self.scenario = scenario
        self.clock = clock

    @classmethod
    def from_project(cls, project: Project, scenario: str | None,
                     clock: Clock) -> SimulatedMachine | None:
        """The machine for a project with an enabled ``simulation:`` section, else None."""
        sim = project.section("simulation")
        if not sim or not sim.get("enabled", True):
            return None
        return cls(project, scenario, clock)

    def scenario_duration_s(self) -> float | None:
        """Duration of the selected scenario (s)."""
        return None

    def start(self) -> None:
        """Start the simulators before the PLC opens its devices."""

    def attach(self, plc: Plc) -> None:
        """Hook the twin into the PLC's cycle."""

    def report(self) -> dict[str, Any]:
        """Accuracy figures of the run."""
        return {}

    def plot(self, path: str) -> None:
        """Draw the run's paths."""

    def stop(self) -> None:
        """Stop the simulators."""
