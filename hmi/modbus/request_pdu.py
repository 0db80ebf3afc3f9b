"""Server side of the Modbus application protocol: request PDUs parsed, responses built.

Written from the Modbus Application Protocol Specification V1.1b3, sections 6.1-6.12
(function codes 1-6, 15 and 16) and 7 (exception responses). Every Modbus server of
this project (the PLC's own, :mod:`hmi.modbus.server`, and the simulated I/O coupler,
:mod:`tools.sim.modbus_coupler`) parses its requests here and keeps only what it does
with the tables.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, IntEnum


class ExceptionCode(IntEnum):
    """The exception codes a server answers with (specification section 7)."""

    ILLEGAL_FUNCTION = 1
    ILLEGAL_DATA_ADDRESS = 2
    ILLEGAL_DATA_VALUE = 3


class Table(Enum):
    """The four Modbus data tables (value: the YAML key)."""

    COILS = "coils"
    DISCRETE_INPUTS = "discrete_inputs"
    HOLDING_REGISTERS = "holding_registers"
    INPUT_REGISTERS = "input_registers"

    @property
    def bits(self) -> bool:
        """Coils and discrete inputs hold bits."""
        return self in (Table.COILS, Table.DISCRETE_INPUTS)

    @property
    def writable(self) -> bool:
        """Coils and holding registers may be written by a client."""
        return self in (Table.COILS, Table.HOLDING_REGISTERS)


_READS = {1: Table.COILS, 2: Table.DISCRETE_INPUTS, 3: Table.HOLDING_REGISTERS,
          4: Table.INPUT_REGISTERS}
_MAX_READ = {True: 2000, False: 125}
"""Most bits / registers one read may ask for (sections 6.1-6.4)."""


class RequestRefused(Exception):
    """A request answered with an exception response.

    Parameters
    ----------
    code
        The exception code sent back.
    """

    def __init__(self, code: ExceptionCode) -> None:
        super().__init__(code)
        self.code = code


@dataclass(frozen=True)
class ReadRequest:
    """Function codes 1-4: ``count`` bits or registers of ``table`` from ``address``."""

    function: int
    table: Table
    address: int
    count: int


@dataclass(frozen=True)
class WriteRequest:
    """Function codes 5, 6, 15 and 16: ``values`` written from ``address``.

    ``values`` holds bools for coils, 16-bit unsigned integers for holding registers.
    """

    function: int
    table: Table
    address: int
    values: tuple[int, ...] | tuple[bool, ...]


def parse_request(pdu: bytes) -> ReadRequest | WriteRequest:
    """The request in ``pdu`` (function code first).

    Raises
    ------
    RequestRefused
        ILLEGAL_FUNCTION for another function code, ILLEGAL_DATA_VALUE for a PDU too
        short, a count out of the specification's range or a byte count that does
        not match it, a single-coil value other than 0x0000 and 0xFF00.
    """
    if not pdu:
        raise RequestRefused(ExceptionCode.ILLEGAL_FUNCTION)
    fc = pdu[0]
    try:
        if fc in _READS:
            table = _READS[fc]
            address, count = struct.unpack(">HH", pdu[1:5])
            if not 1 <= count <= _MAX_READ[table.bits]:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE)
            return ReadRequest(fc, table, address, count)
        if fc in (5, 6):
            address, raw = struct.unpack(">HH", pdu[1:5])
            if fc == 6:
                return WriteRequest(fc, Table.HOLDING_REGISTERS, address, (raw,))
            if raw not in (0x0000, 0xFF00):
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE)
            return WriteRequest(fc, Table.COILS, address, (raw == 0xFF00,))
        if fc in (15, 16):
            address, count, nbytes = struct.unpack(">HHB", pdu[1:6])
            data = pdu[6:6 + nbytes]
            if fc == 15:
                if not 1 <= count <= 1968 or nbytes != (count + 7) // 8 or len(data) != nbytes:
                    raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE)
                return WriteRequest(fc, Table.COILS, address, unpack_bits(data, count))
            if not 1 <= count <= 123 or nbytes != 2 * count or len(data) != nbytes:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE)
            registers = struct.unpack(f">{count}H", data)
            return WriteRequest(fc, Table.HOLDING_REGISTERS, address, registers)
    except struct.error as err:
        raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE) from err
    raise RequestRefused(ExceptionCode.ILLEGAL_FUNCTION)


def read_response(request: ReadRequest, cells: Sequence[int] | Sequence[bool]) -> bytes:
    """The response PDU to ``request`` carrying ``cells`` (bits or 16-bit registers)."""
    if request.table.bits:
        data = pack_bits([bool(c) for c in cells])
    else:
        data = struct.pack(f">{len(cells)}H", *cells)
    return bytes((request.function, len(data))) + data


def write_response(pdu: bytes) -> bytes:
    """The response PDU to a write: its function code, address and value or count."""
    return pdu[:5]


def exception_response(function: int, code: ExceptionCode) -> bytes:
    """The exception response PDU: the function code with its top bit set, the code."""
    return bytes((function | 0x80, code))


def pack_bits(bits: Sequence[bool]) -> bytes:
    """Bits packed eight to a byte, the first in the lowest bit (section 6.1)."""
    out = bytearray((len(bits) + 7) // 8)
    for k, bit in enumerate(bits):
        if bit:
            out[k // 8] |= 1 << (k % 8)
    return bytes(out)


def unpack_bits(data: bytes, count: int) -> tuple[bool, ...]:
    """The first ``count`` bits of ``data``, as :func:`pack_bits` packs them."""
    return tuple(bool(data[k // 8] >> (k % 8) & 1) for k in range(count))
