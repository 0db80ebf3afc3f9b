"""A simulated Modbus TCP I/O coupler: coils, discrete inputs, holding and input registers.

Written from the Modbus application protocol and messaging-on-TCP specifications, so
that tests see every byte: each request frame is recorded, and each reply passes a
``tamper`` hook that may change its function code, unit id, transaction id or data
(what a broken gateway or a hostile peer sends). ``plc sim coupler`` runs it for a
project's ``modbus`` device.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from hmi.modbus.request_pdu import (
    ExceptionCode,
    ReadRequest,
    RequestRefused,
    Table,
    exception_response,
    parse_request,
    read_response,
    write_response,
)
from hmi.modbus.tcp_frames import MbapServer, frame

Tamper = Callable[[int, int, int, bytes], tuple[int, int, int, bytes]]
"""``(transaction id, unit id, function code, data) -> the same, as sent``."""


@dataclass
class Unit:
    coils: list[bool] = field(default_factory=lambda: [False] * 1024)
    discrete: list[bool] = field(default_factory=lambda: [False] * 1024)
    holding: list[int] = field(default_factory=lambda: [0] * 1024)
    input: list[int] = field(default_factory=lambda: [0] * 1024)


class SimulatedIoCoupler:
    """Thread-per-connection Modbus TCP server with the tables of each unit id.

    Parameters
    ----------
    units
        Unit ids served; a request for another unit is not answered (a gateway
        without that target).
    host, port
        Where to listen (port 0: a free one, see :attr:`port`).
    """

    def __init__(self, units: tuple[int, ...] = (1,), host: str = "127.0.0.1",
                 port: int = 0) -> None:
        self.units = {u: Unit() for u in units}
        self.requests: list[tuple[int, bytes]] = []  # (unit id, PDU)
        self.tamper: Tamper | None = None
        self.silent: set[int] = set()
        """Unit ids that get no answer (a cut line, a unit switched off)."""
        self.lock = threading.Lock()
        self._server = _CouplerServer(self, host, port)
        self.port = self._server.start()

    @classmethod
    def for_settings(cls, settings: Mapping[str, Any], host: str = "127.0.0.1",
                     port: int = 0) -> SimulatedIoCoupler:
        """A coupler serving every unit id a ``modbus`` device's blocks address."""
        default = int(settings.get("device_id", 1))
        units = {default} | {int(b["unit_id"]) for b in (settings.get("blocks") or {}).values()
                             if b.get("unit_id") is not None}
        return cls(tuple(sorted(units)), host, port)

    def close(self) -> None:
        """Stop serving (idempotent)."""
        self._server.stop()

    def answer(self, tid: int, unit_id: int, pdu: bytes) -> bytes | None:
        with self.lock:
            self.requests.append((unit_id, pdu))
            unit = self.units.get(unit_id)
            if unit is None or unit_id in self.silent:
                return None  # no such unit: silence, as a gateway without target
            data = self._execute(unit, pdu)
            if self.tamper is not None:
                tid, unit_id, fc, data = self.tamper(tid, unit_id, data[0], data[1:])
                data = bytes((fc,)) + data
        return frame(tid, unit_id, data)

    @staticmethod
    def _execute(unit: Unit, pdu: bytes) -> bytes:
        """The response PDU, the tables changed by a write."""
        try:
            request = parse_request(pdu)
        except RequestRefused as err:
            return exception_response(pdu[0], err.code)
        if isinstance(request, ReadRequest):
            tables: dict[Table, list[Any]] = {
                Table.COILS: unit.coils, Table.DISCRETE_INPUTS: unit.discrete,
                Table.HOLDING_REGISTERS: unit.holding, Table.INPUT_REGISTERS: unit.input}
            table = tables[request.table]
            cells = table[request.address:request.address + request.count]
            if len(cells) < request.count:
                return exception_response(pdu[0], ExceptionCode.ILLEGAL_DATA_ADDRESS)
            return read_response(request, cells)
        target: list[Any] = unit.coils if request.table is Table.COILS else unit.holding
        if request.address + len(request.values) > len(target):
            return exception_response(pdu[0], ExceptionCode.ILLEGAL_DATA_ADDRESS)
        target[request.address:request.address + len(request.values)] = request.values
        return write_response(pdu)


def run_coupler_simulator(settings: Mapping[str, Any], host: str, port: int,
                          stop_event: threading.Event) -> None:
    """Serve a ``modbus`` device's unit ids on ``host:port`` until ``stop_event``."""
    coupler = SimulatedIoCoupler.for_settings(settings, host, port)
    try:
        stop_event.wait()
    finally:
        coupler.close()


class _CouplerServer(MbapServer):
    """The shared MBAP framing, with the coupler shaping each whole reply (tamper)."""

    def __init__(self, coupler: SimulatedIoCoupler, host: str, port: int) -> None:
        super().__init__(lambda unit, pdu: None, host, port)
        self._coupler = coupler

    def reply(self, tid: int, unit: int, pdu: bytes) -> bytes | None:
        return self._coupler.answer(tid, unit, pdu)
