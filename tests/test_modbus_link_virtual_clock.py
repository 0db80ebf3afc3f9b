"""ModbusLink on the virtual clock: a host stall is not a device timeout.

The device's ``timeout_ms`` is real time; on a loaded host a simulated device's answer
can come later than a few milliseconds. On the virtual clock a device that answered its
last request gets a longer wait; one that missed gets only its configured timeout.
"""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Iterator

import pytest
from pymodbus.client import ModbusTcpClient

from runtime.drivers.modbus.link import (
    BLOCKING_ANSWER_S,
    VIRTUAL_CLOCK_ANSWER_S,
    Failure,
    ModbusLink,
    Outcome,
)


class SlowServer:
    """A Modbus TCP server on 127.0.0.1 answering FC3 after ``delay_s``, or never."""

    def __init__(self) -> None:
        self.delay_s = 0.0
        self.silent = False
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.port = self._listener.getsockname()[1]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        self._listener.settimeout(0.05)
        while not self._stop.is_set():
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                continue
            threading.Thread(target=self._answer, args=(conn,), daemon=True).start()

    def _answer(self, conn: socket.socket) -> None:
        conn.settimeout(0.05)
        with conn:
            while not self._stop.is_set():
                try:
                    head = conn.recv(12)
                except TimeoutError:
                    continue
                if len(head) < 12:
                    return
                tid, _pid, _length, unit, fc, _addr, count = struct.unpack(">HHHBBHH", head)
                if self.silent:
                    continue
                time.sleep(self.delay_s)
                body = bytes([unit, fc, 2 * count]) + b"\x00\x2a" * count
                conn.sendall(struct.pack(">HHH", tid, 0, len(body)) + body)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)
        self._listener.close()


@pytest.fixture
def server() -> Iterator[SlowServer]:
    s = SlowServer()
    yield s
    s.close()


def _link(port: int, timeout_ms: float = 5.0) -> ModbusLink:
    client = ModbusTcpClient("127.0.0.1", port=port, timeout=timeout_ms / 1000.0, retries=0,
                             reconnect_delay=0.0, reconnect_delay_max=0.0)
    link = ModbusLink(client, reconnect_ms=10.0, name="slow")
    link.connect_now()
    link.start()
    return link


def _read(client: ModbusTcpClient) -> int:
    rr = client.read_holding_registers(0, count=1, device_id=1)
    assert not rr.isError(), rr
    return int(rr.registers[0])


def _cycle_exchange(link: ModbusLink) -> Outcome:
    """An exchange as a running task makes it: submitted, taken later."""
    assert link.submit(_read)
    outcome = link.take(2.0)
    assert outcome is not None
    return outcome


def test_a_late_answer_is_a_timeout_on_the_real_clock(server: SlowServer) -> None:
    server.delay_s = 0.04  # eight times the device's 5 ms timeout
    link = _link(server.port)
    try:
        assert _cycle_exchange(link).failure is Failure.TIMEOUT
    finally:
        link.stop()


def test_a_blocking_exchange_waits_for_a_slow_answer_the_cycle_would_not(
    server: SlowServer,
) -> None:
    """The first read when a driver opens is commissioning: a busy host's late answer
    is taken there (up to BLOCKING_ANSWER_S), and the cycle's timeout holds after it."""
    server.delay_s = 0.2  # forty times the 5 ms timeout, well within BLOCKING_ANSWER_S
    link = _link(server.port)
    try:
        outcome = link.run_blocking(_read, 0.01)
        assert outcome.ok and outcome.value == 42, outcome
        assert BLOCKING_ANSWER_S >= 1.0
        assert _cycle_exchange(link).failure is Failure.TIMEOUT
    finally:
        link.stop()


def test_on_the_virtual_clock_a_late_answer_is_taken_and_a_silent_device_waits_less(
    server: SlowServer,
) -> None:
    server.delay_s = 0.04
    link = _link(server.port)
    try:
        link.use_virtual_clock(1.0)
        # min(VIRTUAL_CLOCK_ANSWER_S, bound / 2), as use_virtual_clock documents.
        assert link.exchange_budget_s(0.005) == pytest.approx(min(VIRTUAL_CLOCK_ANSWER_S, 0.5))
        outcome = _cycle_exchange(link)
        assert outcome.ok and outcome.value == 42, outcome
        server.silent = True
        outcome = _cycle_exchange(link)
        assert outcome.failure is Failure.TIMEOUT, outcome
        # Missed once: the next requests wait only the configured timeout...
        assert link.exchange_budget_s(0.005) == 0.005
        # ...until the device answers again (within it), then it is trusted again.
        server.silent = False
        server.delay_s = 0.0
        for _ in range(20):
            outcome = _cycle_exchange(link)
            if outcome.ok:
                break
        assert outcome.ok, outcome
        assert link.exchange_budget_s(0.005) > 0.005
    finally:
        link.stop()


def test_after_a_blocking_open_the_cycle_exchanges_wait_their_own_time(
    server: SlowServer,
) -> None:
    """run_blocking's commissioning wait (BLOCKING_ANSWER_S per attempt) ends with it:
    the cycle's inline exchanges of a device that went silent wait the configured
    attempt, not a second each."""
    link = _link(server.port)
    waits: list[float] = []

    def send(client: ModbusTcpClient) -> None:
        waits.append(float(client.comm_params.timeout_connect or 0.0))

    def receive(client: ModbusTcpClient, _token: object) -> int:
        waits.append(float(client.comm_params.timeout_connect or 0.0))
        return _read(client)

    try:
        link.use_virtual_clock(1.0)
        assert link.run_blocking(_read, 0.01).ok
        assert link.send_inline(send, receive)
        link.finish_inline()
        outcome = link.take(2.0)
        assert outcome is not None and outcome.ok, outcome
        server.silent = True
        for _ in range(2):
            assert link.send_inline(send, receive)
            link.finish_inline()
            outcome = link.take(2.0)
            assert outcome is not None and outcome.failure is Failure.TIMEOUT, outcome
        trusted = min(VIRTUAL_CLOCK_ANSWER_S, 0.5)
        # answered, answered (then silent: one trusted wait), missed: the configured one
        assert waits[:4] == [trusted] * 4, waits
        assert waits[4] == waits[5] < trusted and waits[4] < BLOCKING_ANSWER_S, waits
    finally:
        link.stop()
