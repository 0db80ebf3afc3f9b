"""The register block of an analog-input module: where it is, how it is laid out, scaling.

``values = raw * scale + offset`` per channel, turning the device's numbers (counts)
into engineering units. Blocks longer than one request allows (125 registers) are read
in several requests split on value boundaries.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from runtime.drivers.modbus.data_type import ByteOrder, ModbusDataType, WordOrder
from runtime.drivers.modbus.register_codec import decode_registers, encode_values
from runtime.schema import AnyOf, ListOf, Record, Scalar

MAX_REGISTERS_PER_READ = 125
"""Modbus limit on the registers one read (FC3 / FC4) may return."""


class RegisterFunction(Enum):
    """Which register table holds the block."""

    INPUT = "input"
    """Input registers, read with function code 4."""
    HOLDING = "holding"
    """Holding registers, read with function code 3."""


_NUMBER_OR_LIST = AnyOf((Scalar("float"), ListOf(Scalar("float"), min_items=1)))

REGISTER_MAP_SCHEMA = Record(
    {
        "function": Scalar(
            "str",
            default="input",
            choices=("input", "holding"),
            doc="register table: input (FC4) or holding (FC3)",
        ),
        "start_address": Scalar(
            "int",
            default=0,
            minimum=0,
            maximum=65535,
            doc="address (0-based, as on the wire) of channel 0",
        ),
        "channels": Scalar("int", minimum=1, maximum=4096, doc="number of channels"),
        "data_type": Scalar(
            "str",
            default="int16",
            choices=tuple(m.value for m in ModbusDataType),
            doc="type of each channel's value",
        ),
        "byte_order": Scalar(
            "str",
            default="big",
            choices=("big", "little"),
            doc="byte order inside a register (big = Modbus standard)",
        ),
        "word_order": Scalar(
            "str",
            default="big",
            choices=("big", "little"),
            doc="32/64-bit values: big = first register most significant",
        ),
        "scale": AnyOf(
            _NUMBER_OR_LIST.options,
            doc="engineering units per count: one number or one per channel",
        ),
        "offset": AnyOf(
            _NUMBER_OR_LIST.options,
            doc="engineering units at zero counts: one number or one per channel",
        ),
        "unit": Scalar("str", default="", doc="unit of the scaled values, e.g. mT"),
        "max_registers_per_read": Scalar(
            "int",
            default=MAX_REGISTERS_PER_READ,
            minimum=1,
            maximum=MAX_REGISTERS_PER_READ,
            doc="split longer blocks into several reads",
        ),
    },
    required=("channels",),
    doc="register block of the module",
)


@dataclass
class AnalogInputMap:
    """Layout and scaling of an analog-input register block.

    Attributes
    ----------
    channels
        Number of channels ``n``.
    function
        Input or holding registers.
    start_address
        Address of channel 0 (0-based, as on the wire).
    data_type, byte_order, word_order
        Layout of one channel's value.
    scale, offset
        Shape ``(n,)``: engineering value = raw * scale + offset.
    unit
        Unit of the engineering values.
    max_registers_per_read
        Longest single read (registers).
    """

    channels: int
    function: RegisterFunction = RegisterFunction.INPUT
    start_address: int = 0
    data_type: ModbusDataType = ModbusDataType.INT16
    byte_order: ByteOrder = ByteOrder.BIG
    word_order: WordOrder = WordOrder.BIG
    scale: np.ndarray = field(default_factory=lambda: np.ones(0))
    offset: np.ndarray = field(default_factory=lambda: np.zeros(0))
    unit: str = ""
    max_registers_per_read: int = MAX_REGISTERS_PER_READ

    def __post_init__(self) -> None:
        n = self.channels
        self.scale = _per_channel(self.scale if self.scale.size else 1.0, n, "scale")
        self.offset = _per_channel(self.offset if self.offset.size else 0.0, n, "offset")
        if self.max_registers_per_read < self.data_type.registers:
            raise ValueError(
                f"max_registers_per_read must hold one {self.data_type.value} value "
                f"({self.data_type.registers} registers), found {self.max_registers_per_read}"
            )
        if self.start_address + self.register_count > 65536:
            raise ValueError(
                f"block {self.start_address}..{self.start_address + self.register_count - 1} "
                "runs past register 65535"
            )

    @classmethod
    def from_settings(cls, registers: Mapping[str, Any]) -> AnalogInputMap:
        """Build from the resolved ``registers`` settings (see :data:`REGISTER_MAP_SCHEMA`).

        Raises
        ------
        ValueError
            When scale or offset has the wrong length, naming what arrived.
        """
        scale = registers.get("scale")
        offset = registers.get("offset")
        return cls(
            channels=int(registers["channels"]),
            function=RegisterFunction(registers.get("function", "input")),
            start_address=int(registers.get("start_address", 0)),
            data_type=ModbusDataType.parse(registers.get("data_type", "int16")),
            byte_order=ByteOrder(registers.get("byte_order", "big")),
            word_order=WordOrder(registers.get("word_order", "big")),
            scale=np.asarray(1.0 if scale is None else scale, dtype=np.float64),
            offset=np.asarray(0.0 if offset is None else offset, dtype=np.float64),
            unit=str(registers.get("unit", "") or ""),
            max_registers_per_read=int(
                registers.get("max_registers_per_read", MAX_REGISTERS_PER_READ)
            ),
        )

    @property
    def register_count(self) -> int:
        """Registers the whole block occupies."""
        return self.channels * self.data_type.registers

    def read_spans(self) -> list[tuple[int, int]]:
        """``(address, count)`` of each read, split on value boundaries."""
        w = self.data_type.registers
        per_read = (self.max_registers_per_read // w) * w
        spans = []
        address, remaining = self.start_address, self.register_count
        while remaining > 0:
            count = min(per_read, remaining)
            spans.append((address, count))
            address += count
            remaining -= count
        return spans

    def decode(self, registers: np.ndarray) -> np.ndarray:
        """Raw values of all channels, shape ``(n,)``, from the block's registers.

        Raises
        ------
        ValueError
            When the block does not have :attr:`register_count` registers.
        """
        if registers.shape != (self.register_count,):
            raise ValueError(
                f"expected {self.register_count} registers, found shape {registers.shape}"
            )
        return decode_registers(registers, self.data_type, self.byte_order, self.word_order)

    def encode(self, raw: np.ndarray) -> np.ndarray:
        """Registers (uint16, shape ``(register_count,)``) holding raw values ``(n,)``."""
        raw = np.asarray(raw)
        if raw.shape != (self.channels,):
            raise ValueError(f"expected shape ({self.channels},), found {raw.shape}")
        return encode_values(raw, self.data_type, self.byte_order, self.word_order)

    def scale_into(self, raw: np.ndarray, out: np.ndarray) -> None:
        """Write ``raw * scale + offset`` into ``out`` (shape ``(n,)``) without allocating."""
        np.multiply(raw, self.scale, out=out)
        out += self.offset


def _per_channel(value: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{what}: expected one number or {n} numbers, found shape {arr.shape}")
    return arr.copy()
