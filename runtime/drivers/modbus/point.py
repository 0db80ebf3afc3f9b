"""One process-image variable inside a Modbus request block: where it sits, how it is coded.

A point is a bit of a coil/discrete-input block, a bit inside a register, a number of
1, 2 or 4 registers in the device's byte and word order, or a string of registers.
Numbers are scaled ``value = raw * scale + offset`` on read and the inverse on write.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import Enum

from runtime.address import Address
from runtime.drivers.modbus.data_type import ByteOrder, ModbusDataType, WordOrder
from runtime.iec_types import IecType


class PointType(Enum):
    """What a point holds (value: the YAML name)."""

    BOOL = "bool"
    INT16 = "int16"
    UINT16 = "uint16"
    INT32 = "int32"
    UINT32 = "uint32"
    INT64 = "int64"
    UINT64 = "uint64"
    FLOAT32 = "float32"
    FLOAT64 = "float64"
    STRING = "string"

    @property
    def data_type(self) -> ModbusDataType | None:
        """The register data type of a number (None for BOOL and STRING)."""
        return None if self in (PointType.BOOL, PointType.STRING) else ModbusDataType(self.value)

    @property
    def registers(self) -> int:
        """Registers one value takes (strings: see :attr:`Point.length`)."""
        dt = self.data_type
        return 1 if dt is None else dt.registers

    @property
    def is_float(self) -> bool:
        """FLOAT32 or FLOAT64."""
        dt = self.data_type
        return dt is not None and dt.is_float


_STRUCT = {PointType.INT16: "h", PointType.UINT16: "H", PointType.INT32: "i",
           PointType.UINT32: "I", PointType.INT64: "q", PointType.UINT64: "Q",
           PointType.FLOAT32: "f", PointType.FLOAT64: "d"}
_IEC = {PointType.BOOL: IecType.BOOL, PointType.INT16: IecType.INT,
        PointType.UINT16: IecType.UINT, PointType.INT32: IecType.DINT,
        PointType.UINT32: IecType.UDINT, PointType.INT64: IecType.LINT,
        PointType.UINT64: IecType.ULINT, PointType.FLOAT32: IecType.REAL,
        PointType.FLOAT64: IecType.LREAL, PointType.STRING: IecType.STRING}


@dataclass(frozen=True)
class Point:
    """One variable of a block.

    Attributes
    ----------
    name
        Variable name (full, ``<device>.<point>``).
    at
        Index in the block: bit index (coils, discrete inputs) or register index.
    point_type
        What the point holds.
    bit
        Bit 0..15 inside register ``at`` (a BOOL in a register block), else None.
    length
        Registers of a STRING point (two characters each).
    byte_order, word_order
        Layout of the device.
    scale, offset
        ``value = raw * scale + offset``.
    address
        Optional IEC direct address.
    unit
        Unit text.
    """

    name: str
    at: int
    point_type: PointType
    bit: int | None = None
    length: int = 1
    byte_order: ByteOrder = ByteOrder.BIG
    word_order: WordOrder = WordOrder.BIG
    scale: float = 1.0
    offset: float = 0.0
    address: Address | None = None
    unit: str = ""

    @property
    def scaled(self) -> bool:
        """A scale or offset other than identity: the variable is LREAL."""
        return self.scale != 1.0 or self.offset != 0.0

    @property
    def iec_type(self) -> IecType:
        """Type of the variable."""
        if self.scaled and self.point_type not in (PointType.BOOL, PointType.STRING):
            return IecType.LREAL
        return _IEC[self.point_type]

    @property
    def width(self) -> int:
        """Registers (register blocks) or bits (bit blocks) the point takes."""
        if self.point_type is PointType.STRING:
            return self.length
        if self.point_type is PointType.BOOL:
            return 1
        return self.point_type.registers

    # -- registers ------------------------------------------------------------

    def _bytes(self, words: list[int]) -> bytes:
        if self.word_order is WordOrder.LITTLE:
            words = words[::-1]
        data = b"".join(struct.pack(">H", w & 0xFFFF) for w in words)
        if self.byte_order is ByteOrder.LITTLE:
            data = b"".join(data[k + 1:k + 2] + data[k:k + 1] for k in range(0, len(data), 2))
        return data

    def _words(self, data: bytes) -> list[int]:
        if self.byte_order is ByteOrder.LITTLE:
            data = b"".join(data[k + 1:k + 2] + data[k:k + 1] for k in range(0, len(data), 2))
        words = [struct.unpack(">H", data[k:k + 2])[0] for k in range(0, len(data), 2)]
        return words[::-1] if self.word_order is WordOrder.LITTLE else words

    def decode(self, registers: list[int]) -> bool | int | float | str:
        """The variable's value from the block's registers."""
        if self.point_type is PointType.BOOL:
            assert self.bit is not None
            return bool(registers[self.at] >> self.bit & 1)
        words = registers[self.at:self.at + self.width]
        if self.point_type is PointType.STRING:
            # Strings keep the register's own byte order (high byte first unless swapped)
            # and are not word-swapped.
            raw = b"".join(struct.pack(">H" if self.byte_order is ByteOrder.BIG else "<H",
                                       w & 0xFFFF) for w in words)
            return raw.split(b"\x00", 1)[0].decode("latin-1").rstrip()
        value = struct.unpack(">" + _STRUCT[self.point_type], self._bytes(words))[0]
        if self.scaled:
            return float(value) * self.scale + self.offset
        return value  # type: ignore[no-any-return]

    def encode_into(self, value: object, registers: list[int]) -> None:
        """Write the variable's value into the block's registers (bits are merged)."""
        if self.point_type is PointType.BOOL:
            assert self.bit is not None
            mask = 1 << self.bit
            registers[self.at] = (registers[self.at] | mask) if value else (
                registers[self.at] & ~mask)
            return
        if self.point_type is PointType.STRING:
            raw = str(value).encode("latin-1", "replace")[:2 * self.length]
            raw = raw.ljust(2 * self.length, b"\x00")
            fmt = ">H" if self.byte_order is ByteOrder.BIG else "<H"
            for k in range(self.length):
                registers[self.at + k] = struct.unpack(fmt, raw[2 * k:2 * k + 2])[0]
            return
        raw_value = (float(value) - self.offset) / self.scale  # type: ignore[arg-type]
        code = _STRUCT[self.point_type]
        if self.point_type.is_float:
            data = struct.pack(">" + code, raw_value)
        else:
            lo, hi = _int_range(self.point_type)
            n = 0 if math.isnan(raw_value) else round(min(max(raw_value, lo), hi))
            data = struct.pack(">" + code, n)
        registers[self.at:self.at + self.width] = self._words(data)


def _int_range(t: PointType) -> tuple[int, int]:
    bits = 16 * t.registers
    if t in (PointType.INT16, PointType.INT32, PointType.INT64):
        return -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    return 0, 2 ** bits - 1
