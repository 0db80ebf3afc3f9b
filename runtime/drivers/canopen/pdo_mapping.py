"""PDO mapping: the layout of a PDO's bytes and the SDO sequence that installs it."""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from canopen.objectdictionary import ObjectDictionary, datatypes

from runtime.drivers.canopen.object_dictionary import (
    ObjectRef,
    describe,
    find_variable,
    resolve_object,
)
from runtime.drivers.canopen.sdo_write import SdoWrite, encoded_write
from runtime.errors import DriverError

COB_ID_INVALID = 0x8000_0000
"""Bit 31 of a PDO COB-ID: the PDO does not exist (disabled)."""
MAX_PDO_BITS = 64


class PdoDirection(Enum):
    """RPDO: master to drive; TPDO: drive to master (named from the drive's side)."""

    RPDO = "RPDO"
    TPDO = "TPDO"

    @property
    def communication_base(self) -> int:
        """Index of the first communication parameter object (0x1400 / 0x1800)."""
        return 0x1400 if self is PdoDirection.RPDO else 0x1800

    @property
    def mapping_base(self) -> int:
        """Index of the first mapping parameter object (0x1600 / 0x1A00)."""
        return 0x1600 if self is PdoDirection.RPDO else 0x1A00


def default_cob_id(direction: PdoDirection, number: int, node_id: int) -> int:
    """Predefined connection set COB-ID of PDO ``number`` (1..4) of ``node_id``."""
    if not 1 <= number <= 4:
        raise ValueError(f"the predefined connection set covers PDO 1..4, found {number}")
    base = 0x200 if direction is PdoDirection.RPDO else 0x180
    return base + 0x100 * (number - 1) + node_id


@dataclass(frozen=True)
class PdoEntry:
    """One mapped object.

    Attributes
    ----------
    index, subindex
        Object address.
    size_bits
        Mapped length (a multiple of 8 here).
    signed
        Two's complement integer.
    name
        EDS parameter name.
    data_type
        EDS data type code (0x0007 UNSIGNED32, 0x0008 REAL32...).
    """

    index: int
    subindex: int
    size_bits: int
    signed: bool
    name: str
    data_type: int = 0

    @property
    def is_float(self) -> bool:
        """REAL32 or REAL64: carried as IEEE 754 little-endian."""
        return self.data_type in datatypes.FLOAT_TYPES

    @property
    def mapping_value(self) -> int:
        """UNSIGNED32 written to the mapping object: index << 16 | sub << 8 | bits."""
        return (self.index << 16) | (self.subindex << 8) | self.size_bits


@dataclass(frozen=True)
class PdoLayout:
    """The byte layout of one PDO.

    Attributes
    ----------
    direction
        RPDO or TPDO.
    number
        1-based PDO number (RPDO1 is 0x1400/0x1600).
    cob_id
        11-bit CAN identifier.
    entries
        Mapped objects, in frame order.
    """

    direction: PdoDirection
    number: int
    cob_id: int
    entries: tuple[PdoEntry, ...]

    @property
    def size_bytes(self) -> int:
        """Frame data length."""
        return sum(e.size_bits for e in self.entries) // 8

    @property
    def label(self) -> str:
        """``RPDO1`` etc."""
        return f"{self.direction.value}{self.number}"

    def position(self, index: int, subindex: int = 0) -> int | None:
        """Position of an object in :attr:`entries`, None when not mapped."""
        for k, e in enumerate(self.entries):
            if e.index == index and e.subindex == subindex:
                return k
        return None

    def pack(self, values: Sequence[int | float]) -> bytes:
        """Frame data for one value per entry (integers are wrapped to the entry width)."""
        if len(values) != len(self.entries):
            raise ValueError(f"{self.label}: expected {len(self.entries)} values, "
                             f"found {len(values)}")
        out = bytearray()
        for e, v in zip(self.entries, values, strict=True):
            if e.is_float:
                out += struct.pack("<f" if e.size_bits == 32 else "<d", float(v))
                continue
            nbytes = e.size_bits // 8
            out += (int(v) & ((1 << e.size_bits) - 1)).to_bytes(nbytes, "little")
        return bytes(out)

    def unpack(self, data: bytes | bytearray) -> list[int | float]:
        """One value per entry from frame data (float for REAL32/REAL64 entries).

        Raises
        ------
        ValueError
            When ``data`` is shorter than the mapping (says both lengths).
        """
        if len(data) < self.size_bytes:
            raise ValueError(f"{self.label}: expected {self.size_bytes} data bytes, "
                             f"found {len(data)}")
        out: list[int | float] = []
        pos = 0
        for e in self.entries:
            n = e.size_bits // 8
            if e.is_float:
                out.append(struct.unpack_from("<f" if n == 4 else "<d", data, pos)[0])
            else:
                out.append(int.from_bytes(data[pos:pos + n], "little", signed=e.signed))
            pos += n
        return out


def check_pdo_objects(od: ObjectDictionary, node_id: int, direction: PdoDirection,
                      number: int) -> None:
    """Check that the EDS has the communication and mapping objects of one PDO.

    Raises
    ------
    DriverError
        Naming the node, the PDO and the missing object.
    """
    label = f"{direction.value}{number}"
    comm = direction.communication_base + number - 1
    mapping = direction.mapping_base + number - 1
    for index, sub in ((comm, 1), (comm, 2), (mapping, 0)):
        if find_variable(od, index, sub) is None:
            raise DriverError(f"node {node_id}: {label} needs {describe(index, sub)}, "
                              "which the EDS does not have")


def mapped_entry(od: ObjectDictionary, node_id: int, direction: PdoDirection, number: int,
                 k: int, ref: ObjectRef) -> PdoEntry:
    """Check entry ``k`` (1-based) of a PDO against the EDS and give it.

    Checks the mapping entry object exists, the object exists, is PDO-mappable, has
    the access the direction needs (RPDO: writable, TPDO: readable) and is an integer
    of whole bytes or a REAL32/REAL64.

    Raises
    ------
    DriverError
        Naming node, PDO, entry, index and subindex of what is missing or wrong.
    """
    label = f"{direction.value}{number}"
    mapping = direction.mapping_base + number - 1
    if find_variable(od, mapping, k) is None:
        raise DriverError(f"node {node_id}: {label} maps {k} objects or more but the EDS "
                          f"has no mapping entry {describe(mapping, k)}")
    var = resolve_object(od, ref, node_id)
    where = f"node {node_id}: {label} entry {k}: {describe(var.index, var.subindex)} " \
            f"({var.name})"
    if not var.pdo_mappable:
        raise DriverError(f"{where} is not PDO-mappable in the EDS")
    if direction is PdoDirection.RPDO and not var.writable:
        raise DriverError(f"{where} is {var.access_type}; an RPDO needs a writable object")
    if direction is PdoDirection.TPDO and not var.readable:
        raise DriverError(f"{where} is {var.access_type}; a TPDO needs a readable object")
    numeric = var.data_type in datatypes.INTEGER_TYPES or var.data_type in (
        datatypes.REAL32, datatypes.REAL64)
    if not numeric or len(var) % 8:
        raise DriverError(f"{where}: only whole-byte integer or REAL32/REAL64 objects can be "
                          f"mapped, found data type 0x{var.data_type:04X}")
    return PdoEntry(var.index, var.subindex, len(var), var.data_type in datatypes.SIGNED_TYPES,
                    var.name, int(var.data_type or 0))


def layout_of(direction: PdoDirection, number: int, node_id: int,
              entries: Sequence[PdoEntry], cob_id: int | None = None) -> PdoLayout:
    """The layout of checked entries; refuses more than 64 bits.

    Raises
    ------
    DriverError
        When the entries are empty or exceed 64 bits.
    """
    label = f"{direction.value}{number}"
    if not entries:
        raise DriverError(f"node {node_id}: {label} mapping is empty")
    total = sum(e.size_bits for e in entries)
    if total > MAX_PDO_BITS:
        raise DriverError(f"node {node_id}: {label} maps {total} bits, more than "
                          f"{MAX_PDO_BITS}")
    cob = default_cob_id(direction, number, node_id) if cob_id is None else cob_id
    return PdoLayout(direction, number, cob, tuple(entries))


def build_layout(
    od: ObjectDictionary,
    node_id: int,
    direction: PdoDirection,
    number: int,
    refs: Sequence[ObjectRef],
    cob_id: int | None = None,
) -> PdoLayout:
    """Check a mapping against the EDS and give its layout.

    See :func:`check_pdo_objects`, :func:`mapped_entry` and :func:`layout_of`.

    Raises
    ------
    DriverError
        Naming node, PDO, index and subindex of what is missing or wrong.
    """
    check_pdo_objects(od, node_id, direction, number)
    if not refs:
        raise DriverError(f"node {node_id}: {direction.value}{number} mapping is empty")
    entries = [mapped_entry(od, node_id, direction, number, k, ref)
               for k, ref in enumerate(refs, start=1)]
    return layout_of(direction, number, node_id, entries, cob_id)


def pdo_configuration_writes(
    od: ObjectDictionary,
    node_id: int,
    layout: PdoLayout,
    transmission_type: int,
    inhibit_time_ms: float = 0.0,
    event_timer_ms: int = 0,
) -> list[SdoWrite]:
    """The CiA 301 sequence that installs ``layout``.

    Disable the PDO (COB-ID bit 31), set the transmission type, clear the entry count,
    write the entries, set the count; for a TPDO write the inhibit time (100 us units,
    only when not 0) and the event timer (the EDS's, off unless asked for); re-enable
    the PDO with its COB-ID.

    Raises
    ------
    DriverError
        When an inhibit time or event timer is asked for and the EDS lacks the object.
    """
    label = layout.label
    comm = layout.direction.communication_base + layout.number - 1
    mapping = layout.direction.mapping_base + layout.number - 1
    w = [
        encoded_write(od, node_id, comm, 1, layout.cob_id | COB_ID_INVALID,
                      f"{label} disable"),
        encoded_write(od, node_id, comm, 2, transmission_type, f"{label} transmission type"),
        encoded_write(od, node_id, mapping, 0, 0, f"{label} clear mapping"),
    ]
    for k, e in enumerate(layout.entries, start=1):
        w.append(encoded_write(od, node_id, mapping, k, e.mapping_value,
                               f"{label} mapping entry {k}"))
    w.append(encoded_write(od, node_id, mapping, 0, len(layout.entries),
                           f"{label} mapping count"))
    if layout.direction is PdoDirection.TPDO:
        if inhibit_time_ms > 0:
            w.append(encoded_write(od, node_id, comm, 3, round(inhibit_time_ms * 10),
                                   f"{label} inhibit time (100 us)"))
        timer = find_variable(od, comm, 5)
        if event_timer_ms > 0:
            w.append(encoded_write(od, node_id, comm, 5, event_timer_ms,
                                   f"{label} event timer (ms)"))
        elif timer is not None and timer.writable:
            w.append(encoded_write(od, node_id, comm, 5, 0, f"{label} event timer off"))
    w.append(encoded_write(od, node_id, comm, 1, layout.cob_id, f"{label} enable"))
    return w


def disable_unused_writes(
    od: ObjectDictionary,
    node_id: int,
    direction: PdoDirection,
    used: set[int],
) -> list[SdoWrite]:
    """Writes that disable every PDO of ``direction`` in the EDS not in ``used``.

    A drive's default PDOs may be event-driven; left on they would load the bus and
    arrive between SYNCs. The COB-ID keeps its EDS default with bit 31 set.
    """
    out: list[SdoWrite] = []
    for number in range(1, 513):
        if number in used:
            continue
        var = find_variable(od, direction.communication_base + number - 1, 1)
        if var is None or not var.writable:
            continue
        default = var.default if isinstance(var.default, int) else 0
        out.append(encoded_write(od, node_id, var.index, 1, default | COB_ID_INVALID,
                                 f"{direction.value}{number} disable (unused)"))
    return out
