"""A simulated node's PDOs, as its mapping objects (0x1400.., 0x1600.., 0x1800..,
0x1A00..) define them, laid out by the master's own :class:`PdoLayout` (one byte code
for both ends)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from canopen.objectdictionary import ObjectDictionary, datatypes

from runtime.drivers.canopen.object_dictionary import find_variable
from runtime.drivers.canopen.pdo_mapping import COB_ID_INVALID, PdoDirection, PdoEntry, PdoLayout

MAX_PDOS = 512
"""PDO numbers per direction in CiA 301."""


@dataclass
class SimPdo:
    """One PDO of a simulated node."""

    layout: PdoLayout
    transmission_type: int
    sync_count: int = 0
    last_data: bytes | None = None

    @property
    def cob_id(self) -> int:
        return self.layout.cob_id

    @property
    def size_bytes(self) -> int:
        return self.layout.size_bytes


def read_pdos(od: ObjectDictionary, stored: Callable[[int, int], int],
              direction: PdoDirection) -> list[SimPdo]:
    """The valid PDOs of ``direction`` from the stored mapping objects."""
    comm_base, map_base = direction.communication_base, direction.mapping_base
    out = []
    for k in range(MAX_PDOS):
        if find_variable(od, comm_base + k, 1) is None:
            continue
        cob = stored(comm_base + k, 1)
        if cob & COB_ID_INVALID:
            continue
        count = stored(map_base + k, 0)
        entries = []
        for sub in range(1, count + 1):
            value = stored(map_base + k, sub)
            index, subindex, bits = value >> 16, (value >> 8) & 0xFF, value & 0xFF
            var = find_variable(od, index, subindex)
            data_type = int(var.data_type or 0) if var is not None else 0
            signed = var is not None and var.data_type in datatypes.SIGNED_TYPES
            entries.append(PdoEntry(index, subindex, bits, signed,
                                    var.name if var is not None else "", data_type))
        layout = PdoLayout(direction, k + 1, cob & 0x7FF, tuple(entries))
        out.append(SimPdo(layout, stored(comm_base + k, 2)))
    return out
