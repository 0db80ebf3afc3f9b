"""A pymodbus TCP server on its own event loop in a background thread, with fault injection.

Shared by the simulated ADC module and the simulated Modbus drives. The owner keeps the
authoritative register image (thread-safe, see :class:`RegisterImage`); on every
request the server copies it into pymodbus' block before a read and copies written
values into it on a write, then calls the owner's hook. Fault injection per device id:
go silent (requests are dropped, the master times out), answer with an exception code,
and restart (close and reopen the listening socket, dropping every connection).
"""

from __future__ import annotations

import asyncio
import functools
import threading
from collections.abc import Awaitable, Callable, Coroutine, Sequence
from typing import Any

import numpy as np
from pymodbus.constants import ExcCodes
from pymodbus.exceptions import NoSuchIdException
from pymodbus.server import ModbusTcpServer
from pymodbus.simulator import DataType, SimData, SimDevice

from runtime.errors import DriverError

WriteHook = Callable[[int, int, np.ndarray], None]
"""Called on the server thread after a write: ``(device_id, address, registers)``."""

_START_TIMEOUT_S = 5.0


class RegisterImage:
    """The registers of one simulated device, 0..65535, guarded by a lock.

    Parameters
    ----------
    spans
        ``(address, count)`` of each valid register range; requests outside them are
        answered with ILLEGAL_ADDRESS by pymodbus.
    """

    def __init__(self, spans: Sequence[tuple[int, int]]) -> None:
        if not spans:
            raise ValueError("expected at least one register span, found none")
        self.spans = sorted((int(a), int(c)) for a, c in spans)
        self.lock = threading.Lock()
        self.registers = np.zeros(65536, dtype=np.uint16)

    def write(self, address: int, values: np.ndarray | Sequence[int]) -> None:
        """Set registers from ``address`` on (any thread)."""
        arr = np.asarray(values, dtype=np.uint16)
        with self.lock:
            self.registers[address : address + arr.size] = arr

    def read(self, address: int, count: int) -> np.ndarray:
        """Copy of ``count`` registers from ``address`` (any thread)."""
        with self.lock:
            return self.registers[address : address + count].copy()


class ThreadedModbusServer:
    """Modbus TCP server on 127.0.0.1 (or ``host``) serving :class:`RegisterImage` devices.

    Parameters
    ----------
    devices
        Device id -> its register image. Id 0 answers every id not listed.
    host
        Interface to bind.
    port
        Port to bind; 0 picks a free one (see :attr:`port` after :meth:`start`).
    on_write
        Optional hook called after each write.
    """

    def __init__(
        self,
        devices: dict[int, RegisterImage],
        host: str = "127.0.0.1",
        port: int = 0,
        on_write: WriteHook | None = None,
    ) -> None:
        self.devices = devices
        self.host = host
        self.port = port
        self.on_write = on_write
        self._silent: set[int] = set()
        self._exception: dict[int, int] = {}
        self._fault_lock = threading.Lock()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._server: ModbusTcpServer | None = None
        self.requests = 0

    # -- lifecycle ---------------------------------------------------------------

    def start(self) -> int:
        """Start the loop thread and listen; returns the bound port.

        Raises
        ------
        DriverError
            When the port cannot be bound.
        """
        if self._thread is not None:
            return self.port
        loop = asyncio.new_event_loop()
        ready = threading.Event()

        def run() -> None:
            asyncio.set_event_loop(loop)
            loop.call_soon(ready.set)
            loop.run_forever()

        self._loop = loop
        self._thread = threading.Thread(target=run, name=f"modbus-sim-{self.port}", daemon=True)
        self._thread.start()
        ready.wait(_START_TIMEOUT_S)
        try:
            self._call(self._listen())
        except Exception:
            self.stop()
            raise
        return self.port

    def stop(self) -> None:
        """Close the server and every connection, stop the thread (idempotent)."""
        loop, thread = self._loop, self._thread
        if loop is None or thread is None:
            return
        if self._server is not None and loop.is_running():
            try:
                self._call(self._close())
            except Exception:  # stopping must finish even when closing failed
                self._server = None
        loop.call_soon_threadsafe(loop.stop)
        thread.join(_START_TIMEOUT_S)
        loop.run_until_complete(loop.shutdown_asyncgens())
        loop.run_until_complete(loop.shutdown_default_executor())
        loop.close()
        self._loop = None
        self._thread = None

    def restart(self) -> None:
        """Close the listening socket and all connections, then listen again on the same port."""
        self._call(self._close())
        self._call(self._listen())

    def close_listener(self) -> None:
        """Close the listening socket and all connections (the device is unplugged)."""
        self._call(self._close())

    def reopen_listener(self) -> None:
        """Listen again on the same port after :meth:`close_listener`."""
        self._call(self._listen())

    # -- fault injection -----------------------------------------------------------

    def set_silent(self, device_id: int, silent: bool = True) -> None:
        """Drop (no answer) every request to ``device_id`` while ``silent``."""
        with self._fault_lock:
            if silent:
                self._silent.add(device_id)
            else:
                self._silent.discard(device_id)

    def set_exception(self, device_id: int, code: int | None) -> None:
        """Answer every request to ``device_id`` with exception ``code`` (None: normal)."""
        with self._fault_lock:
            if code is None:
                self._exception.pop(device_id, None)
            else:
                self._exception[device_id] = int(code)

    # -- server thread -------------------------------------------------------------

    def _call(self, coro: Coroutine[Any, Any, None]) -> None:
        if self._loop is None:
            coro.close()
            raise DriverError("simulated Modbus server is not started")
        future = asyncio.run_coroutine_threadsafe(coro, self._loop)
        future.result(_START_TIMEOUT_S)

    async def _listen(self) -> None:
        sim_devices = [
            SimDevice(
                id=device_id,
                simdata=[
                    SimData(address=a, count=c, values=0, datatype=DataType.REGISTERS)
                    for a, c in image.spans
                ],
                action=functools.partial(self._action, device_id),
            )
            for device_id, image in self.devices.items()
        ]
        server = ModbusTcpServer(
            sim_devices, address=(self.host, self.port), ignore_missing_devices=True
        )
        await server.serve_forever(background=True)
        sockets = getattr(server.transport, "sockets", None)
        if not sockets:
            server.close()
            raise DriverError(f"cannot listen on {self.host}:{self.port}")
        self.port = int(sockets[0].getsockname()[1])
        self._server = server

    async def _close(self) -> None:
        server, self._server = self._server, None
        if server is not None:
            shutdown: Callable[[], Awaitable[None]] = server.shutdown
            await shutdown()
            # Let the transports' close callbacks run before the port is reused.
            await asyncio.sleep(0)

    async def _action(
        self,
        device_id: int,
        function_code: int,
        start_address: int,
        address: int,
        count: int,
        current_registers: list[int],
        set_values: list[int] | list[bool] | None,
    ) -> ExcCodes | None:
        self.requests += 1
        with self._fault_lock:
            silent = device_id in self._silent
            code = self._exception.get(device_id)
        if silent:
            # pymodbus drops requests for unknown devices when ignore_missing_devices.
            raise NoSuchIdException(f"simulated device {device_id} is silent")
        if code is not None:
            return ExcCodes(code)
        image = self.devices[device_id]
        offset = address - start_address
        if set_values:
            written = np.asarray(set_values, dtype=np.uint16)
            image.write(address, written)
            if self.on_write is not None:
                self.on_write(device_id, address, written)
        else:
            current_registers[offset : offset + count] = image.read(address, count).tolist()
        return None
