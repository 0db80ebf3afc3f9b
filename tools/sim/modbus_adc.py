"""Simulated Modbus analog-input module: the ADC of the Hall array, served on 127.0.0.1.

It serves the register map of the project's ``modbus_ai`` device settings (the same
mapping the driver is given), holding counts set by the caller (the physics twin).
Run standalone by ``plc sim adc CONFIG`` through :func:`run_adc_simulator`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from runtime.drivers.modbus.analog_input import ModbusAnalogInput
from runtime.drivers.modbus.register_map import AnalogInputMap
from tools.sim.modbus_server import RegisterImage, ThreadedModbusServer

CountsSource = Callable[[float], np.ndarray]
"""``t_s -> counts (n,)``: what the module measures at time ``t_s`` (s since start)."""


class SimulatedAdcModule:
    """A Modbus TCP server holding ``n`` channel values in the device's layout.

    Parameters
    ----------
    settings
        The ``modbus_ai`` device settings (register map, device id); host and port of
        the settings are ignored in favour of the arguments.
    host
        Interface to bind.
    port
        Port to bind; 0 picks a free one (read :attr:`port` after :meth:`start`).
    name
        Device name for messages.
    """

    def __init__(
        self,
        settings: Mapping[str, Any],
        host: str = "127.0.0.1",
        port: int = 0,
        name: str = "adc",
    ) -> None:
        resolved = ModbusAnalogInput.resolved(name, settings)
        self.map: AnalogInputMap = ModbusAnalogInput.register_map(name, settings)
        self.device_id = int(resolved["device_id"])
        self._image = RegisterImage([(self.map.start_address, self.map.register_count)])
        self._server = ThreadedModbusServer({self.device_id: self._image}, host, port)

    @property
    def port(self) -> int:
        """The bound TCP port (after :meth:`start`)."""
        return self._server.port

    @property
    def host(self) -> str:
        """The bound interface."""
        return self._server.host

    @property
    def requests(self) -> int:
        """Requests served so far (fault-injected ones included)."""
        return self._server.requests

    def start(self) -> int:
        """Listen; returns the bound port."""
        return self._server.start()

    def stop(self) -> None:
        """Close every socket and stop the server thread (idempotent)."""
        self._server.stop()

    def __enter__(self) -> SimulatedAdcModule:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def set_counts(self, counts: np.ndarray) -> None:
        """Set the channel values (thread-safe).

        Parameters
        ----------
        counts
            Shape ``(n,)``: raw values in the module's data type (int16 counts for the
            Hall ADC), encoded with the map's byte and word order.

        Raises
        ------
        ValueError
            For a wrong shape or values outside the data type.
        """
        arr = np.asarray(counts)
        if arr.shape != (self.map.channels,):
            raise ValueError(f"expected counts of shape ({self.map.channels},), found {arr.shape}")
        self._image.write(self.map.start_address, self.map.encode(arr))

    def set_registers(self, registers: np.ndarray) -> None:
        """Set the block's raw registers (uint16 ``(register_count,)``), bypassing encoding."""
        arr = np.asarray(registers)
        if arr.shape != (self.map.register_count,):
            raise ValueError(
                f"expected registers of shape ({self.map.register_count},), found {arr.shape}"
            )
        self._image.write(self.map.start_address, arr.astype(np.uint16))

    def registers(self) -> np.ndarray:
        """The block as served, uint16 ``(register_count,)``, for checks."""
        return self._image.read(self.map.start_address, self.map.register_count)

    # -- fault injection -----------------------------------------------------------

    def go_silent(self, silent: bool = True) -> None:
        """Stop answering (the master times out) or answer again."""
        self._server.set_silent(self.device_id, silent)

    def answer_exception(self, code: int | None = 4) -> None:
        """Answer every request with Modbus exception ``code`` (None: normal answers)."""
        self._server.set_exception(self.device_id, code)

    def restart(self) -> None:
        """Close the listening socket and every connection, then listen again."""
        self._server.restart()

    def unplug(self) -> None:
        """Close the listening socket and every connection until :meth:`plug_in`."""
        self._server.close_listener()

    def plug_in(self) -> None:
        """Listen again on the same port after :meth:`unplug`."""
        self._server.reopen_listener()


def run_adc_simulator(
    settings: Mapping[str, Any],
    host: str,
    port: int,
    counts_source: CountsSource | None,
    stop_event: threading.Event,
    interval_ms: float = 10.0,
) -> None:
    """Serve the module until ``stop_event`` is set (the ``plc sim adc`` process).

    Parameters
    ----------
    settings
        The project's ``modbus_ai`` device settings.
    host, port
        Where to listen (port 0: a free one, printed at start).
    counts_source
        Called every ``interval_ms`` of real time with the time since start (s);
        returns the counts ``(n,)`` to serve. None serves zeros.
    stop_event
        Set by the caller (signal handler) to stop.
    interval_ms
        Update period of the counts (ms).
    """
    module = SimulatedAdcModule(settings, host, port)
    module.start()
    print(
        f"simulated ADC: {module.map.channels} channels ({module.map.data_type.value}, "
        f"{module.map.function.value} registers from {module.map.start_address}) "
        f"on {module.host}:{module.port} id {module.device_id}",
        flush=True,
    )
    period_s = interval_ms / 1000.0
    t0 = time.monotonic()
    try:
        while not stop_event.is_set():
            if counts_source is not None:
                module.set_counts(counts_source(time.monotonic() - t0))
            stop_event.wait(period_s)
    finally:
        module.stop()
