"""The servers' Modbus request/response codec against pymodbus's client side.

pymodbus (a separate implementation of the same specification) builds every request
and decodes every response; :mod:`hmi.modbus.request_pdu` must read the first and
write the second as it does.
"""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymodbus.framer import FramerSocket
from pymodbus.pdu import DecodePDU, ExceptionResponse
from pymodbus.pdu import bit_message as bits
from pymodbus.pdu import register_message as registers

from hmi.modbus.request_pdu import (
    ExceptionCode,
    ReadRequest,
    RequestRefused,
    Table,
    WriteRequest,
    exception_response,
    parse_request,
    read_response,
    write_response,
)
from hmi.modbus.tcp_frames import frame

MBAP = 7
"""Bytes of the MBAP header before the PDU."""

addresses = st.integers(0, 65535)
READS: dict[int, tuple[Any, Table, int]] = {
    1: (bits.ReadCoilsRequest, Table.COILS, 2000),
    2: (bits.ReadDiscreteInputsRequest, Table.DISCRETE_INPUTS, 2000),
    3: (registers.ReadHoldingRegistersRequest, Table.HOLDING_REGISTERS, 125),
    4: (registers.ReadInputRegistersRequest, Table.INPUT_REGISTERS, 125),
}


def request_pdu(request: Any) -> bytes:
    """The PDU of ``request`` as pymodbus's client sends it."""
    return bytes(FramerSocket(DecodePDU(is_server=False)).buildFrame(request))[MBAP:]


def decoded_response(pdu: bytes) -> Any:
    """``pdu`` in an MBAP frame, decoded by pymodbus's client."""
    used, response = FramerSocket(DecodePDU(is_server=False)).handleFrame(
        frame(1, 1, pdu), 0, 0)
    assert used == MBAP + len(pdu)
    return response


@given(fc=st.sampled_from(sorted(READS)), address=addresses, data=st.data())
def test_reads_are_parsed_as_pymodbus_sends_them(fc: int, address: int,
                                                 data: st.DataObject) -> None:
    cls, table, most = READS[fc]
    count = data.draw(st.integers(1, most))
    parsed = parse_request(request_pdu(cls(address=address, count=count, dev_id=1)))
    assert parsed == ReadRequest(fc, table, address, count)


@given(address=addresses, values=st.lists(st.booleans(), min_size=1, max_size=1968))
def test_coil_writes_are_parsed_as_pymodbus_sends_them(address: int,
                                                       values: list[bool]) -> None:
    many = parse_request(request_pdu(bits.WriteMultipleCoilsRequest(
        address=address, bits=values, dev_id=1)))
    assert many == WriteRequest(15, Table.COILS, address, tuple(values))
    one = parse_request(request_pdu(bits.WriteSingleCoilRequest(
        address=address, bits=values[:1], dev_id=1)))
    assert one == WriteRequest(5, Table.COILS, address, (values[0],))


@given(address=addresses,
       values=st.lists(st.integers(0, 65535), min_size=1, max_size=123))
def test_register_writes_are_parsed_as_pymodbus_sends_them(address: int,
                                                           values: list[int]) -> None:
    many = parse_request(request_pdu(registers.WriteMultipleRegistersRequest(
        address=address, registers=values, dev_id=1)))
    assert many == WriteRequest(16, Table.HOLDING_REGISTERS, address, tuple(values))
    one = parse_request(request_pdu(registers.WriteSingleRegisterRequest(
        address=address, registers=values[:1], dev_id=1)))
    assert one == WriteRequest(6, Table.HOLDING_REGISTERS, address, (values[0],))


@given(cells=st.lists(st.booleans(), min_size=1, max_size=2000), fc=st.sampled_from([1, 2]))
def test_bit_responses_decode_in_pymodbus(cells: list[bool], fc: int) -> None:
    request = ReadRequest(fc, READS[fc][1], 0, len(cells))
    response = decoded_response(read_response(request, cells))
    assert response.function_code == fc
    assert list(response.bits[:len(cells)]) == cells
    assert not any(response.bits[len(cells):])  # padding of the last byte


@given(cells=st.lists(st.integers(0, 65535), min_size=1, max_size=125),
       fc=st.sampled_from([3, 4]))
def test_register_responses_decode_in_pymodbus(cells: list[int], fc: int) -> None:
    request = ReadRequest(fc, READS[fc][1], 0, len(cells))
    response = decoded_response(read_response(request, cells))
    assert response.function_code == fc
    assert list(response.registers) == cells


@pytest.mark.parametrize("fc", [1, 2, 3, 4, 5, 6, 15, 16])
@pytest.mark.parametrize("code", list(ExceptionCode))
def test_exception_responses_decode_in_pymodbus(fc: int, code: ExceptionCode) -> None:
    response = decoded_response(exception_response(fc, code))
    assert isinstance(response, ExceptionResponse)
    assert response.function_code == fc | 0x80
    assert response.exception_code == code


def test_a_write_response_echoes_address_and_value_or_count() -> None:
    pdu = request_pdu(registers.WriteMultipleRegistersRequest(address=7, registers=[1, 2],
                                                               dev_id=1))
    response = decoded_response(write_response(pdu))
    assert (response.function_code, response.address, response.count) == (16, 7, 2)


@pytest.mark.parametrize(("pdu", "code"), [
    (b"", ExceptionCode.ILLEGAL_FUNCTION),
    (bytes((0x2B, 0x0E, 1, 0)), ExceptionCode.ILLEGAL_FUNCTION),   # device id read
    (bytes((0x17,)) + bytes(9), ExceptionCode.ILLEGAL_FUNCTION),  # read/write multiple
    (bytes((3, 0, 0)), ExceptionCode.ILLEGAL_DATA_VALUE),         # too short
    (bytes((3, 0, 0, 0, 0)), ExceptionCode.ILLEGAL_DATA_VALUE),   # count 0
    (bytes((3, 0, 0, 0, 126)), ExceptionCode.ILLEGAL_DATA_VALUE),  # more than 125
    (bytes((1, 0, 0, 0x07, 0xD1)), ExceptionCode.ILLEGAL_DATA_VALUE),  # 2001 bits
    (bytes((5, 0, 0, 0x12, 0x34)), ExceptionCode.ILLEGAL_DATA_VALUE),  # not 0/FF00
    (bytes((15, 0, 0, 0, 9, 1, 0xFF)), ExceptionCode.ILLEGAL_DATA_VALUE),  # 9 bits, 1 byte
    (bytes((16, 0, 0, 0, 2, 4, 0, 1)), ExceptionCode.ILLEGAL_DATA_VALUE),  # data short
    (bytes((16, 0, 0, 0, 124, 248)) + bytes(248), ExceptionCode.ILLEGAL_DATA_VALUE),
])
def test_malformed_requests_are_refused_with_the_specifications_code(
        pdu: bytes, code: ExceptionCode) -> None:
    with pytest.raises(RequestRefused) as info:
        parse_request(pdu)
    assert info.value.code is code
