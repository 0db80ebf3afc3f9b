"""The PLC as a Modbus TCP server: chosen variables at register and bit addresses.

Configured by the project's ``modbus_server:`` section. Reads are answered from the
PLC's latest snapshot (made by the cycle thread between cycles); writes go through
:meth:`hmi.plc_view.PlcView.write_variable`, so they get the same type and limit
checks as HMI writes and are applied at the next cycle boundary. It serves on its own
threads and only talks to a :class:`~hmi.plc_view.PlcView`, so it works as well
against a proxy of a PLC in another process.

Exception responses: 1 illegal function (another FC), 2 illegal data address (an
address no entry covers, a write to a read-only entry or one that covers an entry
only in part), 3 illegal data value (the PLC refused the value: type or limits).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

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
from hmi.modbus.tcp_frames import MbapServer
from hmi.plc_view import PlcView
from runtime.drivers.modbus.data_type import ByteOrder, WordOrder
from runtime.drivers.modbus.point import Point, PointType
from runtime.errors import BindingError
from runtime.schema import ListOf, Record, Scalar

_ENTRY = Record(
    {
        "address": Scalar("int", minimum=0, maximum=65535, doc="first address (0-based)"),
        "variable": Scalar("str", doc="process-image variable"),
        "data_type": Scalar("str", default="int16",
                            choices=("int16", "uint16", "int32", "uint32", "int64", "uint64",
                                     "float32", "float64"),
                            doc="registers only: how the value is coded"),
        "writable": Scalar("bool", default=False, doc="clients may write it (coils and "
                                                      "holding registers)"),
    },
    required=("address", "variable"),
)

MODBUS_SERVER_SCHEMA = Record(
    {
        "enabled": Scalar("bool", True),
        "host": Scalar("str", "127.0.0.1", doc="interface to listen on"),
        "port": Scalar("int", 1502, minimum=0, maximum=65535),
        "unit_id": Scalar("int", 1, minimum=0, maximum=255,
                          doc="unit id answered (0: any)"),
        "word_order": Scalar("str", "big", choices=("big", "little")),
        **{t.value: ListOf(_ENTRY, doc=f"variables in the {t.value.replace('_', ' ')}")
           for t in Table},
    },
    doc="the PLC as a Modbus TCP server",
)


@dataclass(frozen=True)
class Entry:
    """One variable at an address of a table."""

    table: Table
    point: Point
    variable: str
    address: int
    writable: bool

    @property
    def width(self) -> int:
        """Registers (or bits) the entry covers."""
        return self.point.width


Issue = tuple[tuple[str | int, ...], str]


def build_entries(section: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]]
                  ) -> tuple[list[Entry], list[Issue]]:
    """The entries of a ``modbus_server`` section, and every problem with its key path.

    ``info`` is :meth:`PlcView.variable_info` (or the project's variables in that
    form). Checks: the variable exists and is a scalar, its type suits the table
    (BOOL for bits, a number for registers), ``writable`` only on coils and holding
    registers and only for variables writable from the HMI, no two entries overlap.
    """
    issues: list[Issue] = []
    entries: list[Entry] = []
    word = WordOrder(section.get("word_order", "big"))
    for table in Table:
        used: dict[int, str] = {}
        for k, raw in enumerate(section.get(table.value) or []):
            path: tuple[str | int, ...] = ("modbus_server", table.value, k)
            name = str(raw["variable"])
            var = info.get(name)
            if var is None:
                issues.append(((*path, "variable"), f"unknown variable {name!r}"))
                continue
            if var.get("shape"):
                issues.append(((*path, "variable"), f"{name!r} is an array; expected a "
                                                     "scalar variable"))
                continue
            iec = str(var.get("type"))
            if table.bits:
                if iec != "BOOL":
                    issues.append(((*path, "variable"), f"{table.value} hold BOOL "
                                                         f"variables, {name!r} is {iec}"))
                    continue
                point = Point(name, 0, PointType.BOOL, bit=0)
            else:
                if iec in ("BOOL", "STRING"):
                    issues.append(((*path, "variable"), f"registers hold numbers, {name!r} "
                                                         f"is {iec}"))
                    continue
                point = Point(name, 0, PointType(str(raw.get("data_type", "int16"))),
                              byte_order=ByteOrder.BIG, word_order=word)
            writable = bool(raw.get("writable", False))
            if writable and not table.writable:
                issues.append(((*path, "writable"), f"{table.value} are read-only for "
                                                     "clients"))
                continue
            if writable and not var.get("writable"):
                issues.append(((*path, "writable"), f"{name!r} is not writable (declare it "
                                                     "writable: true)"))
                continue
            address = int(raw["address"])
            entry = Entry(table, point, name, address, writable)
            clash = next((used[a] for a in range(address, address + entry.width)
                          if a in used), None)
            if clash is not None or address + entry.width > 65536:
                issues.append(((*path, "address"), f"{table.value} {address}.."
                                                    f"{address + entry.width - 1} overlap "
                                                    f"{clash!r}" if clash else
                               f"{table.value} pass address 65535"))
                continue
            used.update({a: name for a in range(address, address + entry.width)})
            entries.append(entry)
    return entries, issues


class PlcModbusServer:
    """Serve a PLC's variables over Modbus TCP (see the module docstring).

    Parameters
    ----------
    view
        The PLC (or a proxy of it).
    section
        The checked ``modbus_server`` section.
    """

    def __init__(self, view: PlcView, section: Mapping[str, Any]) -> None:
        self.view = view
        self.unit_id = int(section.get("unit_id", 1))
        entries, issues = build_entries(section, view.variable_info())
        if issues:
            from runtime.errors import ConfigError

            raise ConfigError([f"{'.'.join(map(str, p))}: {m}" for p, m in issues])
        self._at: dict[Table, dict[int, Entry]] = {t: {} for t in Table}
        for e in entries:
            self._at[e.table][e.address] = e
        self._server = MbapServer(self._handle, str(section.get("host", "127.0.0.1")),
                                  int(section.get("port", 1502)))
        self.requests = 0
        self.refused = 0

    @property
    def port(self) -> int:
        """The bound port (after :meth:`start`)."""
        return self._server.port

    def start(self) -> int:
        """Listen; returns the bound port."""
        return self._server.start()

    def describe(self) -> dict[str, Any]:
        """``{"port", "requests", "refused"}`` (what a communication process reports)."""
        return {"port": self.port, "requests": self.requests, "refused": self.refused}

    def stop(self) -> None:
        """Stop serving (idempotent)."""
        self._server.stop()

    # -- requests -----------------------------------------------------------------

    def _handle(self, unit: int, pdu: bytes) -> bytes | None:
        if self.unit_id not in (0, unit) or not pdu:
            return None
        self.requests += 1
        try:
            request = parse_request(pdu)
            if isinstance(request, ReadRequest):
                cells = self._cells(request.table, request.address, request.count,
                                    self._values())
                return read_response(request, cells)
            self._write(request)
            return write_response(pdu)
        except RequestRefused as err:
            self.refused += 1
            return exception_response(pdu[0], err.code)

    def _values(self) -> dict[str, Any]:
        return {name: v[0] for name, v in self.view.snapshot()[2].items()}

    def _cells(self, table: Table, address: int, count: int,
               values: Mapping[str, Any]) -> list[int]:
        """The registers (or bits) ``address .. address + count - 1``; every one must
        belong to an entry."""
        out: list[int] = []
        at = self._at[table]
        a = address
        while a < address + count:
            entry = at.get(a) or self._covering(table, a)
            if entry is None:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_ADDRESS)
            value = values.get(entry.variable, 0)
            if table.bits:
                out.append(int(bool(value)))
                a += 1
                continue
            regs = [0] * entry.width
            v = float(value)
            entry.point.encode_into(0 if math.isnan(v) else value, regs)
            start = a - entry.address
            take = regs[start:start + address + count - a]
            out += take
            a += len(take)
        return out

    def _covering(self, table: Table, address: int) -> Entry | None:
        for e in self._at[table].values():
            if e.address <= address < e.address + e.width:
                return e
        return None

    def _write(self, request: WriteRequest) -> None:
        if request.table is Table.COILS:
            self._write_bits(request.address, [bool(v) for v in request.values])
        else:
            self._write_registers(request.address, [int(v) for v in request.values])

    def _write_bits(self, address: int, bits: list[bool]) -> None:
        writes = []
        for k, bit in enumerate(bits):
            entry = self._at[Table.COILS].get(address + k)
            if entry is None or not entry.writable:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_ADDRESS)
            writes.append((entry.variable, bit))
        self._apply(writes)

    def _write_registers(self, address: int, registers: list[int]) -> None:
        writes: list[tuple[str, Any]] = []
        a = address
        end = address + len(registers)
        while a < end:
            entry = self._at[Table.HOLDING_REGISTERS].get(a)
            if entry is None or not entry.writable or a + entry.width > end:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_ADDRESS)
            regs = registers[a - address:a - address + entry.width]
            writes.append((entry.variable, entry.point.decode(regs)))
            a += entry.width
        self._apply(writes)

    def _apply(self, writes: list[tuple[str, Any]]) -> None:
        """Hand each value to the PLC; the first it refuses ends the request (the
        earlier ones of the same request are already queued)."""
        for name, value in writes:
            try:
                self.view.write_variable(name, value)
            except ValueError as err:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_VALUE) from err
            except (PermissionError, BindingError) as err:
                raise RequestRefused(ExceptionCode.ILLEGAL_DATA_ADDRESS) from err

