"""The simulated I/O coupler as the misbehaving Modbus TCP server of the wire tests."""

from __future__ import annotations

from tools.sim.modbus_coupler import SimulatedIoCoupler, Tamper, Unit

RogueServer = SimulatedIoCoupler

__all__ = ["RogueServer", "Tamper", "Unit"]
