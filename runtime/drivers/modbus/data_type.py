"""Data types carried in Modbus registers and the byte and word orders of devices."""

from __future__ import annotations

from enum import Enum

import numpy as np


class ModbusDataType(Enum):
    """Type of one value stored in one or more consecutive 16-bit registers."""

    INT16 = "int16"
    UINT16 = "uint16"
    INT32 = "int32"
    UINT32 = "uint32"
    INT64 = "int64"
    UINT64 = "uint64"
    FLOAT32 = "float32"
    FLOAT64 = "float64"

    @property
    def registers(self) -> int:
        """Number of 16-bit registers one value occupies (1, 2 or 4)."""
        return _REGISTERS[self]

    @property
    def big_endian_dtype(self) -> np.dtype[np.generic]:
        """Numpy dtype of the value laid out most significant byte first."""
        return np.dtype(_BE_DTYPES[self])

    @property
    def is_float(self) -> bool:
        """True for FLOAT32 and FLOAT64."""
        return self in (ModbusDataType.FLOAT32, ModbusDataType.FLOAT64)

    @property
    def integer_range(self) -> tuple[int, int]:
        """Smallest and largest integer the type holds (floats: the int64 range)."""
        return _RANGES.get(self, (-(2**63), 2**63 - 1))

    @classmethod
    def parse(cls, text: str) -> ModbusDataType:
        """The member named by ``text`` (case-insensitive).

        Raises
        ------
        ValueError
            Naming the accepted names and what was found.
        """
        try:
            return cls(str(text).strip().lower())
        except ValueError:
            names = ", ".join(m.value for m in cls)
            raise ValueError(f"expected a data type among {names}, found {text!r}") from None


class ByteOrder(Enum):
    """Order of the two bytes inside one register.

    ``BIG`` is the Modbus standard (most significant byte first on the wire);
    ``LITTLE`` is a device that swaps them.
    """

    BIG = "big"
    LITTLE = "little"


class WordOrder(Enum):
    """Order of the registers of a 32- or 64-bit value.

    ``BIG``: the first (lowest-address) register holds the most significant word
    (``ABCD``); ``LITTLE``: it holds the least significant word (``CDAB``).
    """

    BIG = "big"
    LITTLE = "little"


_REGISTERS: dict[ModbusDataType, int] = {
    ModbusDataType.INT16: 1,
    ModbusDataType.UINT16: 1,
    ModbusDataType.INT32: 2,
    ModbusDataType.UINT32: 2,
    ModbusDataType.INT64: 4,
    ModbusDataType.UINT64: 4,
    ModbusDataType.FLOAT32: 2,
    ModbusDataType.FLOAT64: 4,
}

_BE_DTYPES: dict[ModbusDataType, str] = {
    ModbusDataType.INT16: ">i2",
    ModbusDataType.UINT16: ">u2",
    ModbusDataType.INT32: ">i4",
    ModbusDataType.UINT32: ">u4",
    ModbusDataType.INT64: ">i8",
    ModbusDataType.UINT64: ">u8",
    ModbusDataType.FLOAT32: ">f4",
    ModbusDataType.FLOAT64: ">f8",
}

_RANGES: dict[ModbusDataType, tuple[int, int]] = {
    ModbusDataType.INT16: (-(2**15), 2**15 - 1),
    ModbusDataType.UINT16: (0, 2**16 - 1),
    ModbusDataType.INT32: (-(2**31), 2**31 - 1),
    ModbusDataType.UINT32: (0, 2**32 - 1),
    ModbusDataType.INT64: (-(2**63), 2**63 - 1),
    ModbusDataType.UINT64: (0, 2**64 - 1),
}
