"""Client setup for Modbus TCP and Modbus RTU over a serial port, selected in YAML."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any

from pymodbus.client import ModbusSerialClient, ModbusTcpClient
from pymodbus.client.base import ModbusBaseSyncClient

from runtime.errors import DriverError
from runtime.schema import Node, Scalar
from runtime.settings_record import bind, record_schema, setting

ATTEMPT_SHARE = 0.9
"""Share of ``timeout_ms`` given to the request attempts (the rest is margin)."""


class TransportKind(Enum):
    """How the device is reached."""

    TCP = "tcp"
    RTU = "rtu"


@dataclass(frozen=True)
class TransportSettings:
    """Where and how to reach one Modbus device: the YAML keys every Modbus driver has,
    each declared once (its schema node is the field's, see :mod:`runtime.settings_record`).

    Attributes
    ----------
    kind
        TCP or RTU (YAML key ``transport``).
    host, port
        TCP endpoint.
    device_id
        Unit id put in every request.
    serial_port, baudrate, parity, stopbits, bytesize
        RTU line settings.
    timeout_ms
        Longest wait for one exchange including its retries (ms).
    retries
        Resends of an unanswered request; each attempt waits
        ``timeout_ms / (retries + 1)``.
    reconnect_ms
        Interval between reconnection attempts (ms).
    """

    kind: TransportKind = setting(Scalar(
        "str", default="tcp", choices=("tcp", "rtu"),
        doc="tcp (Modbus TCP) or rtu (Modbus RTU on a serial port)"),
        key="transport", default=TransportKind.TCP)
    host: str = setting(Scalar("str", default="127.0.0.1",
                               doc="TCP: device host name or address"))
    port: int = setting(Scalar("int", default=502, minimum=0, maximum=65535,
                               doc="TCP: device port"))
    device_id: int = setting(Scalar("int", default=1, minimum=0, maximum=255,
                                    doc="Modbus unit / slave id of the device"))
    serial_port: str = setting(Scalar("str", default="",
                                      doc="RTU: serial port, e.g. /dev/ttyUSB0"))
    baudrate: int = setting(Scalar("int", default=19200, minimum=300, maximum=4_000_000,
                                   doc="RTU: bit rate (bit/s)"))
    parity: str = setting(Scalar("str", default="E", choices=("N", "E", "O"),
                                 doc="RTU: parity N (none), E (even) or O (odd)"))
    stopbits: int = setting(Scalar("int", default=1, choices=(1, 2), doc="RTU: stop bits"))
    bytesize: int = setting(Scalar("int", default=8, choices=(7, 8), doc="RTU: data bits"))
    timeout_ms: float = setting(Scalar(
        "float", default=5.0, minimum=0.1, maximum=60_000.0,
        doc="longest wait for one exchange, retries included (ms)"))
    retries: int = setting(Scalar("int", default=0, minimum=0, maximum=10,
                                  doc="resends of an unanswered request within timeout_ms"))
    reconnect_ms: float = setting(Scalar(
        "float", default=500.0, minimum=1.0, maximum=600_000.0,
        doc="interval between reconnection attempts after a loss (ms)"))

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any]) -> TransportSettings:
        """Build from resolved settings holding the :data:`TRANSPORT_FIELDS` keys."""
        return bind(cls, settings)

    @property
    def attempt_timeout_s(self) -> float:
        """Wait for one attempt (s), so that all attempts end within ``timeout_ms``.

        A tenth of the budget is left for pymodbus' own overhead, so that the worker
        gives up on a silent device before the cycle stops waiting for it.
        """
        return ATTEMPT_SHARE * self.timeout_ms / 1000.0 / (self.retries + 1)

    def describe(self) -> str:
        """Endpoint text for messages, e.g. ``tcp 127.0.0.1:502 id 1``."""
        if self.kind is TransportKind.TCP:
            return f"tcp {self.host}:{self.port} id {self.device_id}"
        line = f"{self.baudrate} {self.parity}{self.stopbits}"
        return f"rtu {self.serial_port} {line} id {self.device_id}"


TRANSPORT_FIELDS: dict[str, Node] = record_schema(TransportSettings).fields
"""Schema fields shared by every Modbus driver (merged into each driver's Record)."""


def make_client(transport: TransportSettings) -> ModbusBaseSyncClient:
    """Create (not connect) the pymodbus client for ``transport``.

    pymodbus' own reconnection is switched off: the link that owns the client decides
    when to reconnect, so that no call blocks longer than the configured timeout.

    Raises
    ------
    DriverError
        When the client cannot be created (e.g. RTU without a serial port name).
    """
    timeout_s = transport.attempt_timeout_s
    try:
        client: ModbusBaseSyncClient
        if transport.kind is TransportKind.TCP:
            client = ModbusTcpClient(
                transport.host,
                port=transport.port,
                timeout=timeout_s,
                retries=transport.retries,
                reconnect_delay=0.0,
                reconnect_delay_max=0.0,
            )
        else:
            if not transport.serial_port:
                raise DriverError("rtu transport needs serial_port (e.g. /dev/ttyUSB0), found ''")
            client = ModbusSerialClient(
                transport.serial_port,
                baudrate=transport.baudrate,
                parity=transport.parity,
                stopbits=transport.stopbits,
                bytesize=transport.bytesize,
                timeout=timeout_s,
                retries=transport.retries,
                reconnect_delay=0.0,
                reconnect_delay_max=0.0,
            )
    except DriverError:
        raise
    except Exception as err:  # pymodbus raises assorted types for bad parameters
        raise DriverError(f"cannot create Modbus client for {transport.describe()}: {err}") from err
    # Late replies are skipped by transaction id, and the link closes the connection
    # itself after consecutive timeouts; pymodbus' own counter would close it too.
    client.set_max_no_responses(1_000_000)
    return client
