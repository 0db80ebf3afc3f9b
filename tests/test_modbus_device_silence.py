"""The general ``modbus`` driver against a device that goes silent: the link sees every
unanswered request (one layer counts them), on the virtual and on the real clock."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest
from modbus_rogue import RogueServer

from runtime.drivers.modbus.device import ModbusDevice
from runtime.drivers.modbus.link import TIMEOUTS_BEFORE_RECONNECT
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality

BLOCKS = {
    "a": {"function": "read_holding_registers", "address": 0, "count": 1,
          "points": {"a": {"at": 0}}},
    "b": {"function": "read_input_registers", "address": 0, "count": 1,
          "points": {"b": {"at": 0}}},
    "c": {"function": "read_holding_registers", "address": 0, "count": 1, "unit_id": 2,
          "points": {"c": {"at": 0}}},
}


class Device:
    """A ``modbus`` device of three read blocks (units 1 and 2), 20 ms timeout."""

    def __init__(self, server: RogueServer) -> None:
        settings = {"port": server.port, "timeout_ms": 20.0, "reconnect_ms": 10.0,
                    "stale_after_ms": 30.0, "retries": 0, "blocks": BLOCKS}
        self.image = ProcessImage()
        self.faults: list[Fault] = []
        self.driver = ModbusDevice("io", settings, self.image, self.faults.append)
        self.now_s = 0.0

    def virtual_cycle(self, n: int = 1) -> None:
        """Cycles as the virtual clock runs them: the latch waits for the answers."""
        for _ in range(n):
            self.driver.await_inputs(1.0)
            self._cycle()

    def real_cycle(self) -> None:
        """A 50 ms cycle on the real clock: the latch takes what has come."""
        time.sleep(0.05)
        self._cycle()

    def _cycle(self) -> None:
        self.driver.read_inputs(self.now_s)
        self.driver.write_outputs(self.now_s)
        self.now_s += 0.01

    def stats(self) -> dict[str, Any]:
        stats: dict[str, Any] = self.driver.status()["stats"]
        return stats


@pytest.fixture
def device() -> Iterator[tuple[RogueServer, Device]]:
    server = RogueServer(units=(1, 2))
    dev = Device(server)
    try:
        dev.driver.open()
        yield server, dev
    finally:
        dev.driver.close()
        server.close()


def test_a_silent_device_waits_its_timeout_on_the_virtual_clock(
        device: tuple[RogueServer, Device]) -> None:
    server, dev = device
    dev.virtual_cycle(3)
    server.silent.update({1, 2})
    t0 = time.perf_counter()
    dev.virtual_cycle(20)
    wall = time.perf_counter() - t0
    # 60 unanswered requests: the first may be a host stall (0.5 s on the virtual
    # clock), the others wait the device's 20 ms (each waiting 0.25 s took 15 s).
    assert wall < 5.0
    assert dev.image["io.a"].quality is Quality.BAD
    errors = {f.code for f in dev.faults if f.severity is Severity.ERROR}
    assert errors == {"modbus_timeout"}
    # Unanswered requests in a row drop the connection; the next exchange reopens it.
    assert dev.stats()["reconnects"] >= 60 // TIMEOUTS_BEFORE_RECONNECT - 2
    server.silent.clear()
    dev.virtual_cycle(3)
    assert dev.image["io.a"].quality is Quality.GOOD
    assert dev.image["io.c"].quality is Quality.GOOD


def test_a_silent_device_is_reconnected_on_the_real_clock(
        device: tuple[RogueServer, Device]) -> None:
    server, dev = device
    server.silent.update({1, 2})
    deadline = time.monotonic() + 10.0
    while dev.stats()["reconnects"] < 1 and time.monotonic() < deadline:
        dev.real_cycle()
    assert dev.stats()["reconnects"] >= 1
    server.silent.clear()
    deadline = time.monotonic() + 10.0
    while dev.image["io.a"].quality is not Quality.GOOD and time.monotonic() < deadline:
        dev.real_cycle()
    assert dev.image["io.a"].quality is Quality.GOOD


def test_one_silent_unit_behind_a_gateway_keeps_the_connection(
        device: tuple[RogueServer, Device]) -> None:
    server, dev = device
    server.units[1].holding[0] = 42
    server.silent.add(2)  # the gateway answers for unit 1, not for unit 2
    t0 = time.perf_counter()
    dev.virtual_cycle(20)
    # The dead unit waits its 20 ms per request once it has missed one, though the
    # gateway answers for the other (the stall allowance for each would take 5 s).
    assert time.perf_counter() - t0 < 3.0
    assert dev.image["io.a"].value == 42 and dev.image["io.a"].quality is Quality.GOOD
    assert dev.image["io.c"].quality is Quality.BAD
    assert dev.stats()["reconnects"] == 0
    assert dev.driver.status()["connected"] is True
