"""Identity check before configuration: 0x1000 device type and 0x1018 identity object.

A node that answers with another device type, vendor or product is the wrong device
on that node id (a wiring or addressing fault on the machine), not a configuration
mistake: the master reports it as a fault and leaves the node unconfigured.
"""

from __future__ import annotations

from dataclasses import dataclass

from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from runtime.drivers.canopen.object_dictionary import find_variable
from runtime.drivers.canopen.sdo_configuration import SdoClientLike
from runtime.drivers.canopen.settings import DriveSettings, Profile
from runtime.errors import DriverError, DriverTimeout

_IDENTITY_SUBS = {"vendor_id": 1, "product_code": 2, "revision": 3, "serial": 4}


@dataclass(frozen=True)
class ExpectedIdentity:
    """What a node must report; None entries are not checked.

    Attributes
    ----------
    device_type, device_type_mask
        0x1000 compared under the mask (0xFFFF: the profile number only).
    identity
        0x1018 subindex -> expected value.
    """

    device_type: int | None
    device_type_mask: int
    identity: dict[int, int]


def expected_identity(od: ObjectDictionary, node: DriveSettings) -> ExpectedIdentity:
    """From the YAML ``identity`` first, then the EDS (profile, VendorNumber,
    ProductNumber); revision and serial only when the YAML gives them."""
    ident = node.identity
    if ident.device_type is not None:
        device_type: int | None = ident.device_type
        mask = 0xFFFFFFFF
    else:
        mask = 0xFFFF
        eds_type = find_variable(od, 0x1000, 0)
        if node.profile is not Profile.NONE:
            device_type = node.profile.value
        elif eds_type is not None and isinstance(eds_type.default, int):
            device_type = eds_type.default & 0xFFFF
        else:
            device_type = None
    info = od.device_information
    wanted: dict[int, int | None] = {
        1: ident.vendor_id if ident.vendor_id is not None else info.vendor_number,
        2: ident.product_code if ident.product_code is not None else info.product_number,
        3: ident.revision,
        4: ident.serial,
    }
    return ExpectedIdentity(device_type, mask,
                            {sub: v for sub, v in wanted.items() if v is not None})


def _upload_u32(sdo: SdoClientLike, node_id: int, index: int, sub: int) -> int:
    try:
        raw = sdo.upload(index, sub)
    except SdoAbortedError as err:
        raise DriverError(f"node {node_id}: reading 0x{index:04X}sub{sub} aborted: "
                          f"{err}") from err
    except SdoCommunicationError as err:
        raise DriverTimeout(f"node {node_id}: no SDO answer reading 0x{index:04X}sub{sub}: "
                            f"{err}") from err
    return int.from_bytes(bytes(raw[:4]).ljust(4, b"\x00"), "little")


def identity_mismatches(sdo: SdoClientLike, node_id: int, expected: ExpectedIdentity
                        ) -> list[str]:
    """Upload 0x1000 and the expected 0x1018 entries; one line per value that differs.

    Raises
    ------
    DriverTimeout
        When the node does not answer.
    DriverError
        When the node aborts a read (the object is mandatory in CiA 301).
    """
    out = []
    value = _upload_u32(sdo, node_id, 0x1000, 0)
    if expected.device_type is not None and (
            value & expected.device_type_mask) != expected.device_type:
        what = "profile" if expected.device_type_mask == 0xFFFF else "device type"
        out.append(f"device type 0x1000 is 0x{value:08X}, expected {what} "
                   f"{expected.device_type}" if what == "profile" else
                   f"device type 0x1000 is 0x{value:08X}, expected "
                   f"0x{expected.device_type:08X}")
    names = {v: k for k, v in _IDENTITY_SUBS.items()}
    for sub, want in sorted(expected.identity.items()):
        got = _upload_u32(sdo, node_id, 0x1018, sub)
        if got != want:
            out.append(f"{names[sub]} 0x1018sub{sub} is 0x{got:08X}, expected 0x{want:08X}")
    return out
