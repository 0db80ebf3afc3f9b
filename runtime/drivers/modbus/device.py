"""The general ``modbus`` driver: any Modbus TCP/RTU device as request blocks of variables.

Each block (see :mod:`runtime.drivers.modbus.request_block`) is exchanged every
``period_cycles`` cycles. The exchanges of one cycle run as one job on the link's
worker thread, sent at the end of the cycle (the writes of the outputs just computed,
then the reads) and taken at the start of the next, so the cycle never waits on the
socket; on the virtual clock ``await_inputs`` waits for the job, which makes a run
reproducible. Every reply is checked against its request (function code, unit id,
transaction id, length, echoed address): a mismatch is a protocol fault. Each block
has its own health: a block that fails is STALE, then BAD after ``stale_after_ms``
(at once for a protocol fault), reported once as an ERROR, then INFO when it recovers.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from pymodbus.client.base import ModbusBaseSyncClient

from runtime.address import Area
from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.modbus.device_settings import BLOCK_SCHEMA, DEVICE_SCHEMA, build_blocks
from runtime.drivers.modbus.link import (
    Batch,
    Failure,
    ModbusLink,
    Outcome,
    exchange,
)
from runtime.drivers.modbus.link_health import FAULT_CODES, HealthEvent, LinkHealth
from runtime.drivers.modbus.reply_check import Expected, check_reply
from runtime.drivers.modbus.request_block import RequestBlock, WriteMode
from runtime.drivers.modbus.transport import TransportSettings, make_client
from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import ConfigError, DriverError
from runtime.faults import Severity
from runtime.iec_types import IecType
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record


@dataclass
class _Result:
    """What one block's exchange gave (worker side)."""

    ok: bool
    values: list[Any] = field(default_factory=list)
    payload: list[int] | list[bool] | None = None
    failure: Failure | None = None
    message: str = ""


@dataclass
class _BlockState:
    block: RequestBlock
    variables: list[Variable]
    health: LinkHealth
    acked: list[int] | list[bool] | None = None
    exchanges: int = 0
    failures: int = 0
    last_exchange_s: float | None = None
    """PLC time (s) of this block's previous exchange."""
    owed: bool = False
    """Due at a cycle whose exchange could not be sent (the last one still ran)."""


class ModbusDevice(Driver):
    """Any Modbus device from YAML blocks (see the module docstring)."""

    kind: ClassVar[str] = "modbus"
    settings_schema: ClassVar[Record] = DEVICE_SCHEMA

    @classmethod
    def _blocks(cls, name: str, settings: Mapping[str, Any]) -> list[RequestBlock]:
        resolved = resolve_settings(DEVICE_SCHEMA, settings, name)
        blocks, issues = build_blocks(name, resolved)
        if issues:
            raise ConfigError([f"{name}.{key}: {message}" for key, message in issues])
        return blocks

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> list[tuple[str, str]]:
        """Quantities, points inside blocks, overlaps, addresses (see ``build_blocks``)."""
        # Blocks the schema pass already refused (a key missing or invalid) are left out,
        # so that the others are still checked and nothing is reported twice.
        blocks = settings.get("blocks")
        if isinstance(blocks, Mapping):
            required = BLOCK_SCHEMA.required
            settings = {**settings, "blocks": {
                n: b for n, b in blocks.items()
                if isinstance(b, Mapping) and all(k in b for k in required)
                and all(isinstance(p, Mapping) and "at" in p
                        for p in (b.get("points") or {}).values())}}
            if not settings["blocks"]:
                return []
        try:
            resolved = resolve_settings(DEVICE_SCHEMA, settings)
        except ConfigError as err:
            return [("", issue) for issue in err.issues]
        return build_blocks("", resolved)[1]

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """One variable per point (``<name>.<point>``) and ``<name>.ok``."""
        out = []
        for block in cls._blocks(name, settings):
            area = Area.OUTPUT if block.function.is_write else Area.INPUT
            for p in block.points:
                out.append(Variable(
                    p.name, area, p.iec_type, address=p.address, unit=p.unit,
                    value="" if p.iec_type is IecType.STRING else None,
                    quality=Quality.GOOD if block.function.is_write else Quality.BAD,
                    description=f"{block.describe()}, at {p.at}"
                                + (f" bit {p.bit}" if p.bit is not None else "")))
        out.append(Variable(f"{name}.ok", Area.INPUT, IecType.BOOL, quality=Quality.BAD,
                            description="every read block answered this cycle"))
        return out

    def __init__(self, name: str, settings: Mapping[str, Any], image: ProcessImage,
                 report: FaultReport) -> None:
        super().__init__(name, settings, image, report)
        resolved = resolve_settings(DEVICE_SCHEMA, settings, name)
        self.transport = TransportSettings.from_settings(resolved)
        stale_s = float(resolved["stale_after_ms"]) / 1000.0
        self._states = [
            _BlockState(b, [image[p.name] for p in b.points], LinkHealth(stale_s))
            for b in self._blocks(name, settings)
        ]
        self._ok = image[f"{name}.ok"]
        self._link: ModbusLink | None = None
        self._pending: list[_BlockState] = []
        self._tick = 0
        self._force_writes = True

    # -- life -----------------------------------------------------------------------

    def open(self) -> None:
        """Connect, then read every read block once (its inputs are GOOD from cycle 1).

        Raises
        ------
        DriverError
            When the device cannot be reached or a first read fails (naming the block).
        """
        if self._link is not None:
            raise DriverError(f"{self.name}: already open")
        link = ModbusLink(make_client(self.transport), self.transport.reconnect_ms, self.name)
        try:
            link.connect_now()
        except DriverError as err:
            link.stop()
            raise DriverError(f"{self.name}: cannot connect to "
                              f"{self.transport.describe()}") from err
        link.start()
        self._link = link
        reads = [s for s in self._states if not s.block.function.is_write]
        outcome = link.run_blocking(self._job([(s, None) for s in reads]),
                                    self._job_timeout_s(len(reads)))
        results = self._results(outcome, reads)
        for s, r in zip(reads, results, strict=True):
            if not r.ok:
                self.close()
                raise DriverError(f"{self.name}: first read of {s.block.describe()} from "
                                  f"{self.transport.describe()} failed: {r.message}")
            self._apply(s, r, 0.0)
        self.quality = Quality.GOOD

    def close(self) -> None:
        """Stop the worker and close the connection (idempotent)."""
        link, self._link = self._link, None
        if link is not None:
            link.stop()
        self.quality = Quality.BAD

    # -- cycle ----------------------------------------------------------------------

    def await_inputs(self, timeout_s: float) -> bool:
        """Virtual clock: wait (bounded) for the exchanges sent at the last cycle's end."""
        if self._link is None:
            return True
        self._link.use_virtual_clock(timeout_s)
        if not self._pending:
            return True
        return self._link.wait_idle(timeout_s)

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for the last cycle's exchanges."""
        if self._link is None or not self._pending:
            return True
        return self._link.wait_idle(timeout_s)

    def read_inputs(self, now_s: float) -> None:
        """Latch what the last cycle's exchanges brought; mark what did not come."""
        self.now_s = now_s
        if self._pending and self._link is not None:
            outcome = self._link.take(0.0)
            if outcome is None:
                # Still on their way (a slow device, or a host too busy to run the
                # link's thread): no answer is missed yet; taken at a later latch.
                for s in self._pending:
                    if not s.block.function.is_write:
                        self._late(s, now_s, f"{self.name}: exchanges still running")
            else:
                pending, self._pending = self._pending, []
                for s, r in zip(pending, self._results(outcome, pending), strict=True):
                    self._apply(s, r, now_s)
        reads = [s for s in self._states if not s.block.function.is_write]
        good = all(s.health.quality is Quality.GOOD for s in reads)
        self._ok.set(good, Quality.GOOD if good else Quality.BAD, now_s)
        if self._link is not None:
            self.stats.reconnects = self._link.reconnects
        self.quality = max((s.health.quality for s in self._states), default=Quality.GOOD)
        self.stats.reads += 1
        self.cycle += 1

    def write_outputs(self, now_s: float) -> None:
        """Send the due blocks: changed (or periodic) writes first, then the reads."""
        self.now_s = now_s
        link = self._link
        if link is None:
            return
        tick, self._tick = self._tick, self._tick + 1
        jobs: list[tuple[_BlockState, list[int] | list[bool] | None]] = []
        for s in self._states:
            b = s.block
            due = tick % b.period_cycles == 0 or s.owed
            if not b.function.is_write:
                continue
            payload = b.encode([v.value for v in s.variables])
            changed = payload != s.acked
            if self._force_writes or (due and (b.write_mode is WriteMode.EVERY_PERIOD
                                               or changed)):
                jobs.append((s, payload))
        jobs += [(s, None) for s in self._states
                 if not s.block.function.is_write
                 and (tick % s.block.period_cycles == 0 or s.owed)]
        self._force_writes = False
        if not jobs:
            return
        if link.in_flight:
            # The last exchanges are still running (a slow device): these are owed and
            # go with the next exchange that can be sent.
            for s, _ in jobs:
                s.owed = True
                if not s.block.function.is_write:
                    self._late(s, now_s, f"{self.name}: previous exchanges still running")
            return
        if link.submit(self._job(jobs)):
            self._pending = [s for s, _ in jobs]
            for s, _ in jobs:
                s.owed = False
            self.stats.writes += 1

    def enter_safe_state(self) -> None:
        """The next cycle writes every write block (the PLC has set the safe values)."""
        self._force_writes = True

    def acknowledge(self) -> None:
        """Faults of blocks still failing are reported again."""
        for s in self._states:
            s.health.lost = False

    # -- worker side ----------------------------------------------------------------

    def _job_timeout_s(self, n: int) -> float:
        return max(1, n) * self.transport.timeout_ms / 1000.0 + 0.5

    def _job(self, jobs: list[tuple[_BlockState, list[int] | list[bool] | None]]
             ) -> Batch:
        # One request per block, each accounted by the link on its own: one silent
        # unit fails only its blocks, and a silent device counts as unanswered.
        retries = self.transport.retries
        return Batch(tuple(functools.partial(self._exchange, block=s.block, payload=payload,
                                             retries=retries) for s, payload in jobs),
                     tuple(s.block.unit_id for s, _ in jobs))

    @staticmethod
    def _exchange(client: ModbusBaseSyncClient, block: RequestBlock,
                  payload: list[int] | list[bool] | None, retries: int) -> _Result:
        """One block's request and checked reply; a missing or wrong answer raises
        (``ModbusIOException``, ``ExchangeError``) for the link to account."""
        write = payload is not None
        request = block.write_request(payload) if payload is not None else block.read_request()
        reply = exchange(client, request, retries)
        expected = Expected(block.function.code, block.unit_id, block.count,
                            block.address if write else None, request.transaction_id)
        check_reply(reply, expected, block.describe())
        if write:
            return _Result(True, payload=payload)
        return _Result(True, values=block.decode(reply))

    @staticmethod
    def _results(outcome: Outcome, states: list[_BlockState]) -> list[_Result]:
        if not outcome.ok:
            return [_Result(False, failure=outcome.failure, message=outcome.message)
                    for _ in states]
        each: list[Outcome] = outcome.value
        return [o.value if o.ok else _Result(False, failure=o.failure, message=o.message)
                for o in each]

    # -- cycle side -----------------------------------------------------------------

    @staticmethod
    def _judged_at(s: _BlockState, now_s: float) -> float:
        """The time its staleness is judged at: a block exchanged every N cycles is
        N - 1 cycles old even when it never misses, so it counts from when its answer
        was due."""
        period = s.block.period_cycles
        if s.last_exchange_s is None or period == 1:
            return now_s
        return now_s - (now_s - s.last_exchange_s) * (period - 1) / period

    def _late(self, s: _BlockState, now_s: float, message: str) -> None:
        """An answer not in yet: its data STALE, BAD (one fault) once too old."""
        if s.health.late(self._judged_at(s, now_s), message) is HealthEvent.LOST:
            self.report(FAULT_CODES[Failure.TIMEOUT], f"{self.name}: {s.block.describe()} "
                        f"at {self.transport.describe()}: {message}", Severity.ERROR)
        for var in s.variables:
            var.quality = s.health.quality

    def _apply(self, s: _BlockState, r: _Result, now_s: float) -> None:
        s.exchanges += 1
        judged_s = self._judged_at(s, now_s)
        s.last_exchange_s = now_s
        if r.ok:
            if s.block.function.is_write:
                s.acked = r.payload
            else:
                for var, value in zip(s.variables, r.values, strict=True):
                    var.set(value, Quality.GOOD, now_s)
            if s.health.good(now_s) is HealthEvent.RECOVERED:
                self.report("modbus_recovered", f"{self.name}: {s.block.describe()} answers "
                            "again", Severity.INFO)
            return
        failure = r.failure or Failure.PROTOCOL
        s.failures += 1
        if failure in (Failure.TIMEOUT, Failure.BUSY):
            self.stats.timeouts += 1
        else:
            self.stats.errors += 1
        event = s.health.missed(judged_s, failure, r.message)
        if not s.block.function.is_write:
            for var in s.variables:
                var.quality = s.health.quality
        if event is HealthEvent.LOST:
            self.report(FAULT_CODES[failure], f"{self.name}: {s.block.describe()} at "
                        f"{self.transport.describe()}: {r.message}", Severity.ERROR)

    # -- status ---------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters and each block's health."""
        out = super().status()
        out["endpoint"] = self.transport.describe()
        out["connected"] = bool(self._link and self._link.connected)
        out["blocks"] = {
            s.block.name: {"function": s.block.function.value, "unit_id": s.block.unit_id,
                           "quality": s.health.quality.name, "exchanges": s.exchanges,
                           "failures": s.failures, "last_error": s.health.last_message}
            for s in self._states
        }
        return out
