"""What the Modbus CiA 402 driver keeps per drive."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from runtime.drivers.cia402.axis import Cia402Axis
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.drivers.modbus.drive_homing import ModbusDriveHoming
from runtime.drivers.modbus.drive_register_map import DriveObject, DriveRegisterMap
from runtime.drivers.modbus.link import ModbusLink, Outcome
from runtime.drivers.modbus.link_health import LinkHealth
from runtime.drivers.modbus.transport import TransportSettings


@dataclass
class ModbusDrive:
    """One drive: its endpoint, register map, roles, supervision, link and the state of
    the exchange in flight (written by the cycle thread only)."""

    name: str
    transport: TransportSettings
    reg_map: DriveRegisterMap
    roles: DriveVariables
    sup: DriveSupervision
    health: LinkHealth
    link: ModbusLink | None = None
    pending: bool = False
    stashed: Outcome | None = None
    latched: dict[DriveObject, int] = field(default_factory=dict)
    fresh: bool = False
    clip_reported: bool = False
    sent_profile: tuple[int, ...] = ()
    """The profile objects' values of the exchange in flight."""
    held_profile: tuple[int, ...] | None = None
    """The values the drive answered an exchange with (None: none yet)."""
    raw_map: Mapping[str, Any] = field(default_factory=dict)
    """The drive's register map as configured (to lay out extra cyclic writes)."""
    homing: ModbusDriveHoming | None = None
    """The drive's own homing, when an axis homes by the drive."""

    @property
    def axis(self) -> Cia402Axis:
        """The drive's CiA 402 state machine."""
        return self.sup.axis
