"""One Modbus request block: a function code, an address range, a unit id and its points.

Read blocks (FC1/2/3/4) fill input variables; write blocks (FC5/6/15/16) drain output
variables. The block builds its pymodbus request and checks and decodes the reply.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from pymodbus.pdu import ModbusPDU
from pymodbus.pdu.bit_message import (
    ReadCoilsRequest,
    ReadDiscreteInputsRequest,
    WriteMultipleCoilsRequest,
    WriteSingleCoilRequest,
)
from pymodbus.pdu.register_message import (
    ReadHoldingRegistersRequest,
    ReadInputRegistersRequest,
    WriteMultipleRegistersRequest,
    WriteSingleRegisterRequest,
)

from runtime.drivers.modbus.point import Point


class Function(Enum):
    """Modbus functions a block uses (value: the YAML name)."""

    READ_COILS = "read_coils"
    READ_DISCRETE_INPUTS = "read_discrete_inputs"
    READ_HOLDING_REGISTERS = "read_holding_registers"
    READ_INPUT_REGISTERS = "read_input_registers"
    WRITE_COIL = "write_coil"
    WRITE_REGISTER = "write_register"
    WRITE_COILS = "write_coils"
    WRITE_REGISTERS = "write_registers"

    @property
    def code(self) -> int:
        """Function code on the wire."""
        return _CODES[self]

    @property
    def is_write(self) -> bool:
        """FC5/6/15/16: the block drains outputs."""
        return self.code in (5, 6, 15, 16)

    @property
    def is_bits(self) -> bool:
        """Coils or discrete inputs: one bit per address."""
        return self.code in (1, 2, 5, 15)

    @property
    def table(self) -> str:
        """The data table addressed: coils, discrete inputs, holding or input registers."""
        return {1: "coils", 5: "coils", 15: "coils", 2: "discrete inputs",
                3: "holding registers", 6: "holding registers", 16: "holding registers",
                4: "input registers"}[self.code]

    @property
    def max_count(self) -> int:
        """Largest quantity one request may carry (Modbus application protocol)."""
        return {1: 2000, 2: 2000, 3: 125, 4: 125, 5: 1, 6: 1, 15: 1968, 16: 123}[self.code]


_CODES = {Function.READ_COILS: 1, Function.READ_DISCRETE_INPUTS: 2,
          Function.READ_HOLDING_REGISTERS: 3, Function.READ_INPUT_REGISTERS: 4,
          Function.WRITE_COIL: 5, Function.WRITE_REGISTER: 6, Function.WRITE_COILS: 15,
          Function.WRITE_REGISTERS: 16}


class WriteMode(Enum):
    """When a write block is sent."""

    ON_CHANGE = "on_change"
    """When a value differs from the last one the device acknowledged (and at start)."""
    EVERY_PERIOD = "every_period"
    """Every ``period_cycles`` cycles whatever the values."""


@dataclass(frozen=True)
class RequestBlock:
    """One block of a device.

    Attributes
    ----------
    name
        Block name from YAML.
    function
        Modbus function.
    address
        First address (0-based protocol address).
    count
        Bits or registers.
    unit_id
        Unit id of the requests.
    period_cycles
        Exchanged every this many cycles of the owning task.
    write_mode
        For write blocks.
    points
        The variables in the block.
    """

    name: str
    function: Function
    address: int
    count: int
    unit_id: int
    period_cycles: int
    write_mode: WriteMode
    points: tuple[Point, ...]

    def describe(self) -> str:
        """``read_input_registers 0..3 unit 1`` for messages."""
        last = self.address + self.count - 1
        return f"{self.name}: {self.function.value} {self.address}..{last} unit {self.unit_id}"

    # -- requests ---------------------------------------------------------------

    def read_request(self) -> ModbusPDU:
        """The FC1/2/3/4 request of a read block."""
        # Typed as a factory: mypy refuses to call ``type[ModbusPDU]`` (it is abstract).
        cls: Callable[..., ModbusPDU] = {Function.READ_COILS: ReadCoilsRequest,
               Function.READ_DISCRETE_INPUTS: ReadDiscreteInputsRequest,
               Function.READ_HOLDING_REGISTERS: ReadHoldingRegistersRequest,
               Function.READ_INPUT_REGISTERS: ReadInputRegistersRequest}[self.function]
        request: ModbusPDU = cls(address=self.address, count=self.count, dev_id=self.unit_id)
        return request

    def write_request(self, payload: list[int] | list[bool]) -> ModbusPDU:
        """The FC5/6/15/16 request carrying ``payload`` (bits or registers)."""
        f = self.function
        request: ModbusPDU
        if f is Function.WRITE_COIL:
            request = WriteSingleCoilRequest(address=self.address, bits=[bool(payload[0])],
                                             dev_id=self.unit_id)
        elif f is Function.WRITE_REGISTER:
            request = WriteSingleRegisterRequest(address=self.address,
                                                 registers=[int(payload[0])],
                                                 dev_id=self.unit_id)
        elif f is Function.WRITE_COILS:
            request = WriteMultipleCoilsRequest(address=self.address,
                                                bits=[bool(b) for b in payload],
                                                dev_id=self.unit_id)
        else:
            request = WriteMultipleRegistersRequest(address=self.address,
                                                    registers=[int(r) for r in payload],
                                                    dev_id=self.unit_id)
        return request

    # -- values -----------------------------------------------------------------

    def decode(self, reply: Any) -> list[bool | int | float | str]:
        """One value per point from a checked read reply."""
        if self.function.is_bits:
            bits = list(reply.bits)
            return [bool(bits[p.at]) for p in self.points]
        registers = [int(r) for r in reply.registers]
        return [p.decode(registers) for p in self.points]

    def encode(self, values: list[Any]) -> list[int] | list[bool]:
        """The payload of a write block from one value per point (uncovered bits and
        registers are 0)."""
        if self.function.is_bits:
            bits = [False] * self.count
            for p, v in zip(self.points, values, strict=True):
                bits[p.at] = bool(v)
            return bits
        registers = [0] * self.count
        for p, v in zip(self.points, values, strict=True):
            p.encode_into(v, registers)
        return registers
