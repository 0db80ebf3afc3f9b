"""The general ``modbus`` driver at the wire level: the exact request of every function
code, the decoding of each data type and layout, write on change or every period,
periods in cycles, several unit ids, and mismatched replies (virtual clock)."""

from __future__ import annotations

import struct
from collections.abc import Iterator
from typing import Any

import pytest
from modbus_rogue import RogueServer

from runtime.drivers.modbus.device import ModbusDevice
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality


def h(text: str) -> bytes:
    return bytes.fromhex(text)


class Bench:
    def __init__(self, server: RogueServer, blocks: dict[str, Any], **extra: Any) -> None:
        self.server = server
        settings = {"port": server.port, "timeout_ms": 200.0, "reconnect_ms": 10.0,
                    "stale_after_ms": 25.0, "blocks": blocks, **extra}
        self.image = ProcessImage()
        self.faults: list[Fault] = []
        self.driver = ModbusDevice("io", settings, self.image, self.faults.append)
        self.now_s = 0.0

    def cycle(self, n: int = 1) -> None:
        for _ in range(n):
            self.driver.await_inputs(2.0)
            self.driver.read_inputs(self.now_s)
            self.driver.write_outputs(self.now_s)
            self.now_s += 0.01

    def value(self, name: str) -> Any:
        return self.image[f"io.{name}"].value

    def set(self, name: str, value: Any) -> None:
        self.image[f"io.{name}"].set(value)

    def pdus(self) -> list[tuple[int, bytes]]:
        with self.server.lock:
            out, self.server.requests[:] = list(self.server.requests), []
        return out


@pytest.fixture
def server() -> Iterator[RogueServer]:
    s = RogueServer(units=(1, 2))
    yield s
    s.close()


@pytest.fixture
def bench_of(server: RogueServer) -> Iterator[Any]:
    made: list[Bench] = []

    def make(blocks: dict[str, Any], **extra: Any) -> Bench:
        b = Bench(server, blocks, **extra)
        b.driver.open()
        made.append(b)
        return b

    yield make
    for b in made:
        b.driver.close()


ALL_FUNCTIONS = {
    "coils_in": {"function": "read_coils", "address": 0, "count": 4,
                 "points": {"c0": {"at": 0}, "c3": {"at": 3, "address": "%IX0.3"}}},
    "inputs": {"function": "read_discrete_inputs", "address": 10, "count": 3,
               "points": {"di2": {"at": 2}}},
    "holding": {"function": "read_holding_registers", "address": 100, "count": 8,
                "points": {"i32": {"at": 0, "data_type": "int32", "word_order": "little"},
                           "f32": {"at": 2, "data_type": "float32"},
                           "ready": {"at": 4, "bit": 3},
                           "alarm": {"at": 4, "bit": 15},
                           "name": {"at": 5, "data_type": "string", "length": 2},
                           "swapped": {"at": 7, "data_type": "int16", "byte_order": "little"}}},
    "analog": {"function": "read_input_registers", "address": 0, "count": 5, "unit_id": 2,
               "points": {"temp": {"at": 0, "scale": 0.1, "offset": -5.0, "unit": "degC"},
                          "energy": {"at": 1, "data_type": "uint64"}}},
    "lamp": {"function": "write_coil", "address": 20, "count": 1,
             "points": {"lamp": {"at": 0, "address": "%QX0.0"}}},
    "setpoint": {"function": "write_register", "address": 30, "count": 1,
                 "points": {"setpoint": {"at": 0, "data_type": "int16"}}},
    "valves": {"function": "write_coils", "address": 40, "count": 3,
               "points": {"v0": {"at": 0}, "v2": {"at": 2}}},
    "speed": {"function": "write_registers", "address": 50, "count": 2,
              "points": {"speed": {"at": 0, "data_type": "float32"}}},
}


def test_every_function_code_on_the_wire(server: RogueServer, bench_of: Any) -> None:
    u1, u2 = server.units[1], server.units[2]
    u1.coils[0:4] = [True, False, False, True]
    u1.discrete[10:13] = [False, False, True]
    u1.holding[100:108] = [0x5678, 0x1234, *struct.unpack(">HH", struct.pack(">f", -2.5)),
                           0x8008, 0x4142, 0x4300, 0x3412]
    u2.input[0:5] = [253, 0x0001, 0x0000, 0x0000, 0x0002]
    b = bench_of(ALL_FUNCTIONS)
    first = b.pdus()  # open(): one read of each read block, in YAML order
    assert first == [(1, h("01 0000 0004")), (1, h("02 000a 0003")), (1, h("03 0064 0008")),
                     (2, h("04 0000 0005"))]
    assert b.value("c0") is True and b.value("c3") is True and b.value("di2") is True
    assert b.value("i32") == 0x12345678 and b.value("f32") == -2.5
    assert b.value("ready") is True and b.value("alarm") is True
    assert b.value("name") == "ABC" and b.value("swapped") == 0x1234
    assert b.value("temp") == pytest.approx(20.3) and b.value("energy") == (1 << 48) + 2
    assert b.image["io.temp"].iec_type.value == "LREAL"
    assert b.image["io.energy"].iec_type.value == "ULINT"
    b.set("lamp", True)
    b.set("setpoint", -3)
    b.set("v2", True)
    b.set("speed", 1.5)
    b.cycle(2)
    sent = b.pdus()
    writes = [p for p in sent if p[1][0] in (5, 6, 15, 16)]
    assert writes == [(1, h("05 0014 ff00")), (1, h("06 001e fffd")),
                      (1, h("0f 0028 0003 01 04")),
                      (1, h("10 0032 0002 04") + struct.pack(">f", 1.5))]
    assert u1.coils[20] is True and u1.holding[30] == 0xFFFD
    assert u1.coils[40:43] == [False, False, True]
    assert not b.faults
    assert b.value("ok") is True


def test_write_on_change_or_every_period_and_read_periods(bench_of: Any) -> None:
    b = bench_of({
        "slow": {"function": "read_input_registers", "address": 0, "count": 1,
                 "period_cycles": 3, "points": {"x": {"at": 0}}},
        "out": {"function": "write_register", "address": 0, "count": 1,
                "points": {"y": {"at": 0}}},
        "beat": {"function": "write_register", "address": 1, "count": 1, "write": "every_period",
                 "period_cycles": 2, "points": {"z": {"at": 0}}},
    })
    b.pdus()
    b.cycle(6)
    codes = [(p[0], p[1:3]) for _, p in b.pdus()]
    reads = [c for c in codes if c[0] == 4]
    out_writes = [c for c in codes if c == (6, h("0000"))]
    beat_writes = [c for c in codes if c == (6, h("0001"))]
    assert len(reads) == 2  # cycles 0 and 3
    assert len(out_writes) == 1  # the start-up write, then no change
    assert len(beat_writes) == 3  # cycles 0, 2, 4
    b.set("y", 7)
    b.cycle(2)
    assert [p for _, p in b.pdus() if p[:3] == h("06 0000")] == [h("06 0000 0007")]


def test_silent_unit_fails_its_blocks_only(server: RogueServer, bench_of: Any) -> None:
    b = bench_of({
        "a": {"function": "read_holding_registers", "address": 0, "count": 1,
              "points": {"a": {"at": 0}}},
        "b": {"function": "read_holding_registers", "address": 0, "count": 1, "unit_id": 2,
              "points": {"b": {"at": 0}}},
    })
    server.units.pop(2)  # unit 2 stops answering (a gateway without its target)
    server.units[1].holding[0] = 42
    b.cycle(6)
    assert b.value("a") == 42 and b.image["io.a"].quality is Quality.GOOD
    assert b.image["io.b"].quality is Quality.BAD
    errors = [f for f in b.faults if f.severity is Severity.ERROR]
    assert [f.code for f in errors] == ["modbus_timeout"]
    assert "b: read_holding_registers 0..0 unit 2" in errors[0].message
    assert b.value("ok") is False
    status = b.driver.status()["blocks"]
    assert status["a"]["quality"] == "GOOD" and status["b"]["quality"] == "BAD"


def test_write_echo_for_another_address_is_a_protocol_fault(server: RogueServer,
                                                          bench_of: Any) -> None:
    b = bench_of({"out": {"function": "write_register", "address": 5, "count": 1,
                          "points": {"y": {"at": 0}}}})
    server.tamper = lambda tid, unit, fc, data: (tid, unit, fc, h("0006") + data[2:])
    b.set("y", 1)
    b.cycle(2)
    errors = [f for f in b.faults if f.severity is Severity.ERROR]
    assert [f.code for f in errors] == ["modbus_protocol"]
    assert "reply for address 6, expected 5" in errors[0].message


def test_fc3_reply_to_an_fc4_block_is_a_protocol_fault(server: RogueServer,
                                                       bench_of: Any) -> None:
    b = bench_of({"ai": {"function": "read_input_registers", "address": 0, "count": 2,
                         "points": {"x": {"at": 0}}}})
    server.units[1].input[0] = 9
    server.tamper = lambda tid, unit, fc, data: (tid, unit, 3 if fc == 4 else fc, data)
    b.cycle(2)
    assert b.image["io.x"].quality is Quality.BAD
    assert [f.code for f in b.faults if f.severity is Severity.ERROR] == ["modbus_protocol"]
