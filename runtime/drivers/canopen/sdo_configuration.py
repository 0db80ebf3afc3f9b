"""The SDO configuration sequence of one node, built from its EDS, and its run."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from runtime.drivers.canopen.node_mapping import NodeMapping, map_node
from runtime.drivers.canopen.object_dictionary import describe, find_variable, resolve_object
from runtime.drivers.canopen.pdo_mapping import (
    PdoDirection,
    PdoLayout,
    disable_unused_writes,
    pdo_configuration_writes,
)
from runtime.drivers.canopen.sdo_write import SdoWrite, encoded_write
from runtime.drivers.canopen.settings import DriveSettings, MasterSettings, Profile
from runtime.drivers.cia402.objects import CSP_OBJECTS, Cia402Object
from runtime.errors import DriverError, DriverTimeout

SYNC_TRANSMISSION = 1
"""PDO transmission type: synchronous, every SYNC."""



class SdoClientLike(Protocol):
    """What the sequence needs of an SDO client (canopen's ``SdoClient`` fits)."""

    def download(self, index: int, subindex: int, data: bytes,
                 force_segment: bool = False) -> None: ...

    def upload(self, index: int, subindex: int) -> bytes: ...


@dataclass(frozen=True)
class DrivePlan:
    """What the master will write to a node and the PDOs that result."""

    writes: tuple[SdoWrite, ...]
    mapping: NodeMapping

    @property
    def rpdo(self) -> PdoLayout:
        """RPDO1's layout (the first one)."""
        return self.mapping.rpdos[0].layout

    @property
    def tpdo(self) -> PdoLayout:
        """TPDO1's layout (the first one)."""
        return self.mapping.tpdos[0].layout


def interpolation_period(period_ms: float) -> tuple[int, int]:
    """0x60C2 encoding of a period: (units UINT8, index INT8), period = units * 10^index s.

    Raises
    ------
    ValueError
        When the period is not expressible with units <= 255 and index in -6..0.
    """
    # Coarsest exact index first: 10 ms is (10, -3) rather than (100, -4).
    for index in range(0, -7, -1):
        units = period_ms / 1000.0 / 10.0 ** index
        if abs(units - round(units)) < 1e-6 and 1 <= round(units) <= 255:
            return round(units), index
    raise ValueError(f"cannot express {period_ms} ms as units * 10^index s with units 1..255")


def eds_profile_issue(od: ObjectDictionary, drive: DriveSettings) -> str | None:
    """Why the EDS's device type 0x1000 does not match the node's profile, None if it does."""
    if drive.profile is Profile.NONE:
        return None
    device_type = find_variable(od, 0x1000, 0)
    if device_type is None or not isinstance(device_type.default, int):
        return None
    if device_type.default & 0xFFFF != drive.profile.value:
        return (f"node {drive.node_id}: EDS device type 0x{device_type.default:08X} is not "
                f"a CiA {drive.profile.value} device (expected profile {drive.profile.value} "
                "in the low 16 bits)")
    return None


def heartbeat_issue(drive: DriveSettings, master: MasterSettings) -> str | None:
    """Why the node's producer heartbeat does not suit the master's consumer time."""
    if master.heartbeat_consumer_ms <= 0:
        return None
    if drive.heartbeat_ms <= 0:
        return (f"node {drive.node_id}: heartbeat_consumer_ms is "
                f"{master.heartbeat_consumer_ms} but the node's heartbeat_ms is 0")
    if drive.heartbeat_ms >= master.heartbeat_consumer_ms:
        return (f"node {drive.node_id}: heartbeat_ms {drive.heartbeat_ms} must be shorter "
                f"than heartbeat_consumer_ms {master.heartbeat_consumer_ms}")
    return None


def plan_drive(od: ObjectDictionary, drive: DriveSettings, master: MasterSettings,
               device: str = "") -> DrivePlan:
    """Check the node's EDS and build its configuration writes, without bus traffic.

    Raises
    ------
    DriverError
        Naming node, index and subindex of each missing or unsuitable object (every
        mapping problem, one per line).
    """
    n = drive.node_id
    problem = eds_profile_issue(od, drive)
    if problem is not None:
        raise DriverError(problem)
    mapping, issues = map_node(od, device, drive)
    if issues:
        raise DriverError("\n".join(message for _, message in issues))
    if drive.profile is Profile.CIA402:
        for obj in CSP_OBJECTS:
            if find_variable(od, obj, 0) is None:
                raise DriverError(f"node {n}: CiA 402 object {describe(obj, 0)} is not in "
                                  "the EDS")
    problem = heartbeat_issue(drive, master)
    if problem is not None:
        raise DriverError(problem)

    w: list[SdoWrite] = []
    w.append(encoded_write(od, n, 0x1017, 0, drive.heartbeat_ms, "producer heartbeat time"))
    sync_cob = find_variable(od, 0x1005, 0)
    if sync_cob is not None and sync_cob.writable:
        w.append(encoded_write(od, n, 0x1005, 0, master.sync_cob_id, "SYNC COB-ID (consumer)"))
    cycle = find_variable(od, 0x1006, 0)
    if cycle is not None and cycle.writable:
        w.append(encoded_write(od, n, 0x1006, 0, round(master.sync_period_ms * 1000),
                               "communication cycle period (us)"))
    w += disable_unused_writes(od, n, PdoDirection.RPDO,
                               set(range(1, len(mapping.rpdos) + 1)))
    w += disable_unused_writes(od, n, PdoDirection.TPDO,
                               set(range(1, len(mapping.tpdos) + 1)))
    for plan in (*mapping.rpdos, *mapping.tpdos):
        s = plan.settings
        w += pdo_configuration_writes(od, n, plan.layout, s.transmission_type,
                                      s.inhibit_time_ms, s.event_timer_ms)
    if drive.profile is Profile.CIA402:
        w += _cia402_writes(od, drive, master)
    for extra in drive.sdo:
        if isinstance(extra.ref, int):
            index, sub = extra.ref, extra.subindex
        else:
            var = resolve_object(od, extra.ref, n) if extra.subindex == 0 else None
            index = var.index if var is not None else int(str(extra.ref), 0)
            sub = var.subindex if var is not None else extra.subindex
        w.append(encoded_write(od, n, index, sub, extra.value, "user SDO"))
    return DrivePlan(tuple(w), mapping)


def _cia402_writes(od: ObjectDictionary, drive: DriveSettings,
                   master: MasterSettings) -> list[SdoWrite]:
    n = drive.node_id
    w = [encoded_write(od, n, Cia402Object.MODES_OF_OPERATION, 0, drive.mode.value,
                       "modes of operation")]
    period = Cia402Object.INTERPOLATION_TIME_PERIOD
    if find_variable(od, period, 1) is not None and find_variable(od, period, 2) is not None:
        try:
            units, index = interpolation_period(master.sync_period_ms)
        except ValueError as err:
            raise DriverError(f"node {n}: 0x60C2: {err}") from err
        w.append(encoded_write(od, n, period, 1, units, "interpolation time period value"))
        w.append(encoded_write(od, n, period, 2, index, "interpolation time index"))
    if drive.following_error_window is not None:
        w.append(encoded_write(od, n, Cia402Object.FOLLOWING_ERROR_WINDOW, 0,
                               drive.following_error_window,
                               "following error window (counts)"))
    if drive.following_error_timeout_ms is not None:
        w.append(encoded_write(od, n, Cia402Object.FOLLOWING_ERROR_TIMEOUT, 0,
                               drive.following_error_timeout_ms,
                               "following error time out (ms)"))
    return w




def apply_writes(sdo: SdoClientLike, node_id: int, writes: tuple[SdoWrite, ...]) -> None:
    """Download each write in order; the first failure stops the sequence.

    Raises
    ------
    DriverTimeout
        When the drive does not answer within the SDO client's timeout.
    DriverError
        When the drive aborts a write (naming node, index, subindex and abort code).
    """
    for w in writes:
        try:
            sdo.download(w.index, w.subindex, w.data)
        except SdoAbortedError as err:
            raise DriverError(f"node {node_id}: SDO write {w.describe()} aborted: {err}") from err
        except SdoCommunicationError as err:
            raise DriverTimeout(f"node {node_id}: no SDO answer to {w.describe()}: "
                                f"{err}") from err
