"""Which simulator stands in for which drive driver, keyed by the driver's ``kind``.

The simulated machine looks a device's driver up here instead of branching on names; a
new drive bus adds one entry. Each entry starts its simulator and says which settings
the PLC's driver needs to reach it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass
class StartedSimulator:
    """A started drive simulator and what the master must use to reach it.

    Attributes
    ----------
    simulator
        The simulator (``start``, ``stop``, ``positions_counts``; ``step`` when stepped).
    settings
        Device settings that replace the project's for the PLC (e.g. host and ports).
    stepped
        The machine advances it each cycle (Modbus drives); CANopen drives move on SYNC.
    """

    simulator: Any
    settings: dict[str, Any] = field(default_factory=dict)
    stepped: bool = False


def _canopen(name: str, settings: Mapping[str, Any]) -> StartedSimulator:
    from tools.sim.canopen_drive import SimulatedCanopenDrives

    sim = SimulatedCanopenDrives.from_settings(settings)
    sim.start()
    return StartedSimulator(sim)


def _modbus_drives(name: str, settings: Mapping[str, Any]) -> StartedSimulator:
    from tools.sim.modbus_drive import SimulatedModbusDrives

    sim = SimulatedModbusDrives(settings, "127.0.0.1", 0, name=name)
    sim.start()
    return StartedSimulator(sim, sim.master_settings(), stepped=True)


DRIVE_SIMULATORS: dict[str, Callable[[str, Mapping[str, Any]], StartedSimulator]] = {
    "canopen": _canopen,
    "modbus_drives": _modbus_drives,
}
"""Driver kind -> a function that starts its simulator for one device."""
