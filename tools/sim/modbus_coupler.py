"""A simulated Modbus TCP I/O coupler: coils, discrete inputs, holding and input registers.

Written from the Modbus application protocol and messaging-on-TCP specifications, so
that tests see every byte: each request frame is recorded, and each reply passes a
``tamper`` hook that may change its function code, unit id, transaction id or data
(what a broken gateway or a hostile peer sends). ``plc sim coupler`` runs it for a
project's ``modbus`` device.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from hmi.modbus.tcp_frames import MbapServer, frame

Tamper = Callable[[int, int, int, bytes], tuple[int, int, int, bytes]]
"""``(transaction id, unit id, function code, data) -> the same, as sent``."""


@dataclass
class Unit:
    coils: list[bool] = field(default_factory=lambda: [False] * 1024)
    discrete: list[bool] = field(default_factory=lambda: [False] * 1024)
    holding: list[int] = field(default_factory=lambda: [0] * 1024)
    input: list[int] = field(default_factory=lambda: [0] * 1024)


def _pack_bits(bits: list[bool]) -> bytes:
    out = bytearray((len(bits) + 7) // 8)
    for k, b in enumerate(bits):
        if b:
            out[k // 8] |= 1 << (k % 8)
    return bytes(out)


def _unpack_bits(data: bytes, count: int) -> list[bool]:
    return [bool(data[k // 8] >> (k % 8) & 1) for k in range(count)]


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
            fc = pdu[0]
            if unit is None or unit_id in self.silent:
                return None  # no such unit: silence, as a gateway without target
            data = self._execute(unit, fc, pdu[1:])
            if fc not in (1, 2, 3, 4, 5, 6, 15, 16):
                fc |= 0x80
            if self.tamper is not None:
                tid, unit_id, fc, data = self.tamper(tid, unit_id, fc, data)
        return frame(tid, unit_id, bytes((fc,)) + data)

    @staticmethod
    def _execute(unit: Unit, fc: int, args: bytes) -> bytes:
        if fc in (1, 2):
            addr, count = struct.unpack(">HH", args[:4])
            bits = (unit.coils if fc == 1 else unit.discrete)[addr:addr + count]
            packed = _pack_bits(bits)
            return bytes((len(packed),)) + packed
        if fc in (3, 4):
            addr, count = struct.unpack(">HH", args[:4])
            regs = (unit.holding if fc == 3 else unit.input)[addr:addr + count]
            return bytes((2 * len(regs),)) + b"".join(struct.pack(">H", r) for r in regs)
        if fc == 5:
            addr, value = struct.unpack(">HH", args[:4])
            unit.coils[addr] = value == 0xFF00
            return args[:4]
        if fc == 6:
            addr, value = struct.unpack(">HH", args[:4])
            unit.holding[addr] = value
            return args[:4]
        if fc == 15:
            addr, count, _n = struct.unpack(">HHB", args[:5])
            unit.coils[addr:addr + count] = _unpack_bits(args[5:], count)
            return args[:4]
        if fc == 16:
            addr, count, _n = struct.unpack(">HHB", args[:5])
            unit.holding[addr:addr + count] = [
                struct.unpack(">H", args[5 + 2 * k:7 + 2 * k])[0] for k in range(count)]
            return args[:4]
        return bytes((1,))  # exception 1: illegal function (fc | 0x80 set by the caller)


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
