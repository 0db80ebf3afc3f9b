"""A reply that does not answer its request is a protocol fault, never GOOD data: the
analog-input driver against a Modbus TCP server that answers with another function
code, unit id, transaction id or length (issue 12, item 3)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from modbus_rogue import RogueServer

from runtime.drivers.modbus.analog_input import ModbusAnalogInput
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality

Tamper = Callable[[int, int, int, bytes], tuple[int, int, int, bytes]]


@pytest.fixture
def server() -> Iterator[RogueServer]:
    s = RogueServer(units=(1, 2))
    s.units[1].input[0:4] = [10, 20, 30, 40]
    s.units[1].holding[0:4] = [1, 2, 3, 4]
    yield s
    s.close()


def run_ai(server: RogueServer, read_mode: str, cycles: int = 3, tamper: Tamper | None = None
           ) -> tuple[ProcessImage, list[Fault], ModbusAnalogInput]:
    settings: dict[str, Any] = {
        "port": server.port, "timeout_ms": 60.0, "reconnect_ms": 10.0, "stale_after_ms": 1000.0,
        "read_mode": read_mode,
        "registers": {"channels": 4, "function": "input", "start_address": 0}}
    image = ProcessImage()
    faults: list[Fault] = []
    drv = ModbusAnalogInput("ai", settings, image, faults.append)
    try:
        drv.open()  # its first read must succeed
        server.units[1].input[0:4] = [11, 21, 31, 41]
        server.tamper = tamper
        for k in range(cycles):
            drv.await_inputs(1.0)
            drv.read_inputs(k * 0.01)
            drv.write_outputs(k * 0.01)
    finally:
        drv.close()
    return image, faults, drv


def fc3_for_fc4(tid: int, unit: int, fc: int, data: bytes) -> tuple[int, int, int, bytes]:
    return tid, unit, 3 if fc == 4 else fc, data


def other_unit(tid: int, unit: int, fc: int, data: bytes) -> tuple[int, int, int, bytes]:
    return tid, 2, fc, data


def short_reply(tid: int, unit: int, fc: int, data: bytes) -> tuple[int, int, int, bytes]:
    return tid, unit, fc, bytes((data[0] - 2,)) + data[1:-2]  # 3 registers for 4


def other_transaction(tid: int, unit: int, fc: int, data: bytes) -> tuple[int, int, int, bytes]:
    return (tid + 7) & 0xFFFF, unit, fc, data


@pytest.mark.parametrize("read_mode", ["sync", "prefetch"])
def test_good_replies_are_good(server: RogueServer, read_mode: str) -> None:
    image, faults, _ = run_ai(server, read_mode)
    assert image["ai.counts"].quality is Quality.GOOD
    assert image["ai.counts"].value.tolist() == [11, 21, 31, 41]
    assert not faults
    assert all(pdu[0] == 4 for _, pdu in server.requests)


@pytest.mark.parametrize("read_mode", ["sync", "prefetch"])
@pytest.mark.parametrize(("tamper", "says"), [
    (fc3_for_fc4, "function code 3 to a function 4 request"),
    (short_reply, "3 registers, expected 4"),
    (other_unit, "answer from unit id 2 to a request for unit id 1"),
    (other_transaction, "transaction id"),
])
def test_mismatched_reply_is_a_protocol_fault(server: RogueServer, read_mode: str,
                                              tamper: Tamper, says: str) -> None:
    image, faults, drv = run_ai(server, read_mode, tamper=tamper)
    assert image["ai.counts"].quality is Quality.BAD
    assert 11 not in image["ai.counts"].value.tolist()  # the tampered replies never latched
    errors = [f for f in faults if f.severity is Severity.ERROR]
    assert errors, faults
    # pymodbus alone would drop a frame of another unit or transaction and let the
    # request time out; the driver names each mismatch a protocol fault at once.
    assert {f.code for f in errors} == {"modbus_protocol"}, faults
    assert says in errors[0].message
    assert drv.stats.errors >= 1
