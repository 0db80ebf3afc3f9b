"""``ModbusAnalogInput``: an analog-input module (ADC) read over Modbus TCP or RTU.

Process image, for a device named ``adc`` with ``n`` channels:

- ``adc.counts`` (DINT[n], input): raw decoded values (floats rounded, clipped to DINT),
- ``adc.values`` (LREAL[n], input): ``raw * scale + offset`` in the map's unit,
- ``adc.ok`` (BOOL, input): True when this cycle's values are fresh.

Read modes:

- ``sync``: the input latch sends the read and waits for it, at most ``timeout_ms``.
- ``prefetch``: the read is sent at output publish and taken at the next latch without
  waiting; the data are one cycle older, the latch never blocks. On the virtual clock
  ``await_inputs`` waits (bounded) for that read, so runs are reproducible; there the
  cycle thread sends the request and receives the answer itself (the link's inline
  exchange: same frames, no hand-off to the link's worker thread).

A missed read keeps the last values and marks them STALE; no good read for
``stale_after_ms`` makes them BAD with one ERROR fault (``modbus_timeout``,
``modbus_exception`` or ``modbus_protocol``); recovery is reported as INFO
``modbus_recovered``. The link reconnects in the background every ``reconnect_ms``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from enum import Enum
from typing import Any

import numpy as np
from pymodbus.client.base import ModbusBaseSyncClient
from pymodbus.pdu import ModbusPDU
from pymodbus.pdu.register_message import ReadHoldingRegistersRequest, ReadInputRegistersRequest

from runtime.address import Area
from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.modbus.link import (
    Failure,
    ModbusLink,
    Outcome,
    exchange,
    receive_response,
    send_request,
)
from runtime.drivers.modbus.link_health import FAULT_CODES, HealthEvent, LinkHealth
from runtime.drivers.modbus.register_map import (
    REGISTER_MAP_SCHEMA,
    AnalogInputMap,
    RegisterFunction,
)
from runtime.drivers.modbus.reply_check import Expected, check_reply
from runtime.drivers.modbus.transport import TRANSPORT_FIELDS, TransportSettings, make_client
from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import ConfigError, DriverError
from runtime.faults import Severity
from runtime.iec_types import IecType
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record, Scalar

_DINT_MIN, _DINT_MAX = -(2**31), 2**31 - 1


class ReadMode(Enum):
    """When the driver reads the module."""

    SYNC = "sync"
    PREFETCH = "prefetch"


class ModbusAnalogInput(Driver):
    """Analog-input module over Modbus (see the module docstring for the behaviour)."""

    kind = "modbus_ai"
    settings_schema = Record(
        {
            **TRANSPORT_FIELDS,
            "read_mode": Scalar(
                "str",
                default="sync",
                choices=("sync", "prefetch"),
                doc="sync: read at the latch within timeout_ms; prefetch: sent at publish, "
                "taken at the next latch",
            ),
            "stale_after_ms": Scalar(
                "float",
                default=50.0,
                minimum=0.0,
                doc="age of the last good read (ms) beyond which the values are BAD",
            ),
            "registers": REGISTER_MAP_SCHEMA,
        },
        required=("registers",),
        doc="analog-input module on Modbus TCP or RTU",
    )

    @classmethod
    def resolved(cls, name: str, settings: Mapping[str, Any]) -> dict[str, Any]:
        """Settings with defaults, checked (raises ``ConfigError`` naming the key)."""
        return resolve_settings(cls.settings_schema, settings, name)

    @classmethod
    def register_map(cls, name: str, settings: Mapping[str, Any]) -> AnalogInputMap:
        """The register map described by ``settings`` (also used by the simulator).

        Raises
        ------
        ConfigError
            For invalid settings, naming the key path.
        """
        resolved = cls.resolved(name, settings)
        try:
            return AnalogInputMap.from_settings(resolved["registers"])
        except ValueError as err:
            raise ConfigError([f"{name}.registers: {err}"]) from None

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """``<name>.counts`` (DINT[n]), ``<name>.values`` (LREAL[n]), ``<name>.ok`` (BOOL)."""
        reg_map = cls.register_map(name, settings)
        n = reg_map.channels
        return [
            Variable(
                f"{name}.counts",
                Area.INPUT,
                IecType.DINT,
                (n,),
                quality=Quality.BAD,
                description="raw decoded channel values",
            ),
            Variable(
                f"{name}.values",
                Area.INPUT,
                IecType.LREAL,
                (n,),
                quality=Quality.BAD,
                unit=reg_map.unit,
                description="scaled channel values",
            ),
            Variable(
                f"{name}.ok",
                Area.INPUT,
                IecType.BOOL,
                quality=Quality.BAD,
                description="True when this cycle's values are fresh",
            ),
        ]

    def __init__(
        self,
        name: str,
        settings: Mapping[str, Any],
        image: ProcessImage,
        report: FaultReport,
    ) -> None:
        resolved = self.resolved(name, settings)
        super().__init__(name, resolved, image, report)
        self.map = self.register_map(name, settings)
        self.transport = TransportSettings.from_settings(resolved)
        self.read_mode = ReadMode(resolved["read_mode"])
        self._counts = image[f"{name}.counts"]
        self._values = image[f"{name}.values"]
        self._ok = image[f"{name}.ok"]
        n = self.map.channels
        for var, shape in ((self._counts, (n,)), (self._values, (n,))):
            if var.shape != shape:
                raise ConfigError(
                    [f"{var.name}: expected shape {shape} for {n} channels, found {var.shape}"]
                )
        self._scaled = np.zeros(n)
        self._clipped = np.zeros(n)
        self.health = LinkHealth(float(resolved["stale_after_ms"]) / 1000.0)
        self._link: ModbusLink | None = None
        self._pending_since_s: float | None = None
        self._read_request_s = 0.0
        self._first_latch = True
        # Set by the first await_inputs: the task runs on the virtual clock.
        self._virtual = False
        spans = self.map.read_spans()
        self._single_span: tuple[int, int] | None = spans[0] if len(spans) == 1 else None

    # -- lifecycle ---------------------------------------------------------------

    def open(self) -> None:
        """Connect, start the link and read the block once to check the map.

        Raises
        ------
        DriverError
            When the device cannot be reached or rejects the configured block.
        """
        if self._link is not None:
            return
        link = ModbusLink(make_client(self.transport), self.transport.reconnect_ms, self.name)
        try:
            link.connect_now()
        except DriverError as err:
            link.stop()
            raise DriverError(
                f"{self.name}: cannot connect to {self.transport.describe()}"
            ) from err
        link.start()
        outcome = link.run_blocking(self._read_job, self.transport.timeout_ms / 1000.0 + 0.5)
        if not outcome.ok:
            link.stop()
            raise DriverError(
                f"{self.name}: first read of {self._describe_block()} from "
                f"{self.transport.describe()} failed: {outcome.message}"
            )
        self._link = link
        self._first_latch = True
        self._apply(outcome, self.now_s)

    def close(self) -> None:
        """Stop the link and close the connection (safe to call twice)."""
        link, self._link = self._link, None
        if link is not None:
            link.stop()
        self.quality = Quality.BAD

    # -- cycle -------------------------------------------------------------------

    def read_inputs(self, now_s: float) -> None:
        """Latch the block into ``counts``/``values``/``ok`` (never waits past timeout_ms)."""
        self.now_s = now_s
        self.cycle += 1
        if self._first_latch:
            # The age of the data counts from the first cycle, on the task's clock.
            self._first_latch = False
            self.health.restart(now_s)
        link = self._link
        if link is None:
            self._miss(now_s, Failure.DISCONNECTED, f"{self.name}: driver is not open")
            return
        if self.read_mode is ReadMode.SYNC:
            budget_s = link.exchange_budget_s(self.transport.timeout_ms / 1000.0)
            deadline = time.monotonic() + budget_s
            # A read left over from a late cycle ends within its own timeout: wait for
            # it inside this cycle's budget rather than skip the cycle.
            if link.wait_idle(budget_s) and link.submit(self._read_job):
                outcome = link.take(max(deadline - time.monotonic(), 0.0))
                if outcome is None:
                    outcome = Outcome(
                        failure=Failure.TIMEOUT,
                        message=f"{self.name}: no answer within {self.transport.timeout_ms} ms",
                    )
            else:
                outcome = Outcome(
                    failure=Failure.BUSY, message=f"{self.name}: previous read still running"
                )
            self._apply(outcome, now_s)
            return
        # Prefetch: take what the read sent at the last publish brought, never wait.
        if self._pending_since_s is None:
            return
        outcome = link.take(0.0)
        if outcome is None:
            outcome = Outcome(
                failure=Failure.TIMEOUT,
                message=f"{self.name}: read sent at the last publish not answered yet",
            )
        self._pending_since_s = None
        self._apply(outcome, self._read_request_s if outcome.ok else now_s)

    def write_outputs(self, now_s: float) -> None:
        """Prefetch mode: send the next read; sync mode: nothing to send."""
        self.now_s = now_s
        if self.read_mode is not ReadMode.PREFETCH or self._link is None:
            return
        link = self._link
        if self._virtual and self._single_span is not None:
            sent = link.send_inline(self._send_read, self._receive_read)
        else:
            sent = link.submit(self._read_job)
        if sent:
            self._read_request_s = now_s
        # When the previous read is still running, the next latch takes its outcome.
        self._pending_since_s = now_s

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for the read in flight."""
        if self._link is None:
            return True
        return self._link.wait_idle(timeout_s)

    def await_inputs(self, timeout_s: float) -> bool:
        """Virtual clock: wait (bounded) until the read in flight, if any, has its answer.

        An inline read (sent by the cycle thread) is received here when the device's
        timeout fits in ``timeout_s``; otherwise the reads go through the link's worker.
        """
        self._virtual = self.transport.timeout_ms / 1000.0 <= timeout_s
        if self._link is None:
            return True
        self._link.use_virtual_clock(timeout_s)
        return self._link.wait_idle(timeout_s)

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters, endpoint and connection state."""
        out = super().status()
        out.update(
            endpoint=self.transport.describe(),
            read_mode=self.read_mode.value,
            connected=bool(self._link and self._link.connected),
            last_error=self.health.last_message,
        )
        return out

    # -- internals ---------------------------------------------------------------

    def _read_job(self, client: ModbusBaseSyncClient) -> np.ndarray:
        """Worker side: read every span, decode the block; raw values, shape (n,)."""
        device_id = self.transport.device_id
        parts: list[list[int]] = []
        request_cls = (ReadInputRegistersRequest if self.map.function is RegisterFunction.INPUT
                       else ReadHoldingRegistersRequest)
        for address, count in self.map.read_spans():
            request = request_cls(address=address, count=count, dev_id=device_id)
            rr = exchange(client, request, self.transport.retries)
            what = f"read {self.map.function.value} registers {address}..{address + count - 1}"
            registers = check_reply(rr, self._expected(count, request.transaction_id),
                                    what).registers
            parts.append(registers)
        block = np.fromiter(
            (r for part in parts for r in part), dtype=np.uint16, count=self.map.register_count
        )
        return self.map.decode(block)

    def _expected(self, count: int, transaction_id: int | None = None) -> Expected:
        fc = 4 if self.map.function is RegisterFunction.INPUT else 3
        return Expected(fc, self.transport.device_id, count, transaction_id=transaction_id)

    def _send_read(self, client: ModbusBaseSyncClient) -> ModbusPDU:
        """Inline read, first half: send the request for the single span."""
        assert self._single_span is not None
        address, count = self._single_span
        request_cls = (ReadInputRegistersRequest if self.map.function is RegisterFunction.INPUT
                       else ReadHoldingRegistersRequest)
        request = request_cls(address=address, count=count, dev_id=self.transport.device_id)
        return send_request(client, request)

    def _receive_read(self, client: ModbusBaseSyncClient, request: ModbusPDU) -> np.ndarray:
        """Inline read, second half: the answer, decoded as :meth:`_read_job` does."""
        assert self._single_span is not None
        address, count = self._single_span
        rr = receive_response(client, request, self.transport.retries)
        what = f"read {self.map.function.value} registers {address}..{address + count - 1}"
        expected = self._expected(count, request.transaction_id)
        registers = check_reply(rr, expected, what).registers
        block = np.fromiter(registers, dtype=np.uint16, count=self.map.register_count)
        return self.map.decode(block)

    def _apply(self, outcome: Outcome, stamp_s: float) -> None:
        self.stats.last_exchange_ms = outcome.duration_ms
        if self._link is not None:
            self.stats.reconnects = self._link.reconnects
        if not outcome.ok:
            assert outcome.failure is not None
            self._miss(stamp_s, outcome.failure, outcome.message)
            return
        raw: np.ndarray = outcome.value
        self.map.scale_into(raw, self._scaled)
        np.clip(np.rint(raw), _DINT_MIN, _DINT_MAX, out=self._clipped)
        self._counts.set(self._clipped, Quality.GOOD, stamp_s)
        self._values.set(self._scaled, Quality.GOOD, stamp_s)
        self._ok.set(True, Quality.GOOD, stamp_s)
        self.stats.reads += 1
        self.quality = Quality.GOOD
        if self.health.good(self.now_s) is HealthEvent.RECOVERED:
            self.report(
                "modbus_recovered",
                f"{self.name}: reads from {self.transport.describe()} resumed",
                Severity.INFO,
            )

    def _miss(self, now_s: float, failure: Failure, message: str) -> None:
        if failure in (Failure.TIMEOUT, Failure.BUSY):
            self.stats.timeouts += 1
        else:
            self.stats.errors += 1
        event = self.health.missed(self.now_s, failure, message)
        quality = self.health.quality
        # Keep the last values; only their quality and the ok flag change.
        self._counts.quality = quality
        self._values.quality = quality
        self._ok.set(False, quality, now_s)
        self.quality = quality
        if event is HealthEvent.LOST:
            age_ms = (self.now_s - self.health.last_good_s) * 1000.0
            self.report(
                FAULT_CODES[failure],
                f"{self.name}: no good data from {self.transport.describe()} for "
                f"{age_ms:.0f} ms ({message})",
                Severity.ERROR,
            )

    def _describe_block(self) -> str:
        first = self.map.start_address
        last = first + self.map.register_count - 1
        return f"{self.map.function.value} registers {first}..{last}"
