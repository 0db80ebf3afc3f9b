"""One cycle's register exchange with a Modbus CiA 402 drive: the writes of the
controlword, target and profile objects in the map's write groups, then the reads of
its read groups, run on the drive's link worker (never on the cycle thread)."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from pymodbus.client.base import ModbusBaseSyncClient

from runtime.drivers.modbus.drive_record import ModbusDrive
from runtime.drivers.modbus.drive_register_map import DriveObject, RegisterGroup
from runtime.drivers.modbus.link import checked

Exchange = Callable[[ModbusBaseSyncClient], dict[DriveObject, int]]
"""A job for the drive's link: writes, then the values read back."""

PROFILE_ROLES = {
    DriveObject.PROFILE_VELOCITY: "profile_velocity",
    DriveObject.PROFILE_ACCELERATION: "profile_acceleration",
    DriveObject.PROFILE_DECELERATION: "profile_deceleration",
    DriveObject.TARGET_VELOCITY: "target_velocity",
}
"""The drive role each profile object's value comes from."""


def profile_values(drive: ModbusDrive,
                   objects: tuple[DriveObject, ...]) -> dict[DriveObject, int]:
    """The profile ``objects`` (those of the drive's mode) from the drive's roles,
    clipped to the map's types."""
    out: dict[DriveObject, int] = {}
    for obj in objects:
        slot = drive.reg_map.slots[obj]
        lo, hi = slot.data_type.integer_range
        value = int(getattr(drive.roles, PROFILE_ROLES[obj]).value or 0)
        out[obj] = min(max(value, lo), hi)
    return out


def exchange(drive: ModbusDrive, values: Mapping[DriveObject, int]) -> Exchange:
    """The job writing ``values`` (every object of the map's write groups) and reading
    the read groups back."""
    writes = [(group.address, encode_group(group, values).tolist())
              for group in drive.reg_map.write_groups]
    device_id = drive.transport.device_id

    def job(client: ModbusBaseSyncClient) -> dict[DriveObject, int]:
        for address, registers in writes:
            rr = client.write_registers(address, registers, device_id=device_id)
            checked(rr, f"write registers {address}..{address + len(registers) - 1}")
        return read_groups(client, drive)

    return job


def read_groups(client: ModbusBaseSyncClient, drive: ModbusDrive) -> dict[DriveObject, int]:
    """Every object of the drive's read groups, decoded (one request per group).

    Raises
    ------
    ValueError
        An answer with another number of registers than asked for.
    """
    out: dict[DriveObject, int] = {}
    device_id = drive.transport.device_id
    for group in drive.reg_map.read_groups:
        rr = client.read_holding_registers(group.address, count=group.count,
                                           device_id=device_id)
        what = f"read holding registers {group.address}..{group.address + group.count - 1}"
        registers = np.asarray(checked(rr, what).registers, dtype=np.uint16)
        if registers.shape != (group.count,):
            raise ValueError(f"{what}: expected {group.count} registers, found {registers.size}")
        for slot in group.slots:
            offset = slot.address - group.address
            out[slot.obj] = slot.decode(registers[offset : offset + slot.registers])
    return out


def encode_group(group: RegisterGroup, values: Mapping[DriveObject, int]) -> np.ndarray:
    """The registers of a write group holding ``values`` (uint16, ``(group.count,)``)."""
    out = np.zeros(group.count, dtype=np.uint16)
    for slot in group.slots:
        offset = slot.address - group.address
        out[offset : offset + slot.registers] = slot.encode(values[slot.obj])
    return out
