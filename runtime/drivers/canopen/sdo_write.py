"""One SDO download of a configuration sequence, encoded with the EDS's data type."""

from __future__ import annotations

import struct
from dataclasses import dataclass

from canopen.objectdictionary import ObjectDictionary

from runtime.drivers.canopen.object_dictionary import describe, find_variable
from runtime.errors import DriverError


@dataclass(frozen=True)
class SdoWrite:
    """A value to download to ``index``/``subindex``.

    Attributes
    ----------
    index, subindex
        Object address.
    data
        Little-endian bytes as the object's EDS data type encodes the value.
    purpose
        What the write does, for error messages (e.g. ``"TPDO1 mapping entry 2"``).
    """

    index: int
    subindex: int
    data: bytes
    purpose: str

    def describe(self) -> str:
        """``0x1A00sub1 = 10 00 41 60 (TPDO1 mapping entry 1)``."""
        return f"{describe(self.index, self.subindex)} = {self.data.hex(' ')} ({self.purpose})"


def encoded_write(
    od: ObjectDictionary,
    node_id: int,
    index: int,
    subindex: int,
    value: int | float | str,
    purpose: str,
) -> SdoWrite:
    """An :class:`SdoWrite` of ``value`` encoded with the EDS type of the object.

    Raises
    ------
    DriverError
        When the EDS lacks the object, the object is read-only, or the value does not
        fit its type (naming node, index and subindex).
    """
    var = find_variable(od, index, subindex)
    where = f"node {node_id}: {describe(index, subindex)} ({purpose})"
    if var is None:
        raise DriverError(f"{where}: object not in the EDS")
    if not var.writable:
        raise DriverError(f"{where}: object is {var.access_type}, not writable")
    try:
        data = var.encode_raw(value)
    except (struct.error, TypeError, ValueError) as err:
        raise DriverError(f"{where}: value {value!r} does not fit data type "
                          f"0x{var.data_type:04X}: {err}") from err
    return SdoWrite(index, subindex, bytes(data), purpose)
