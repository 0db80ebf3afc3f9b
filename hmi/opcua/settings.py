"""Settings of the OPC UA server: the ``opcua:`` section of a project and ``--opcua``."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from runtime.errors import ConfigError
from runtime.schema import Record, Scalar

DEFAULT_PORT = 4840
"""The port IANA registered for OPC UA's binary protocol."""

class SecurityMode(Enum):
    """Which endpoints the server offers."""

    NONE = "none"
    """Only the unsecured endpoint (passwords would cross the wire in clear)."""
    BASIC256SHA256 = "basic256sha256"
    """Unsecured plus Basic256Sha256 Sign and SignAndEncrypt; passwords are encrypted."""
    BASIC256SHA256_ONLY = "basic256sha256_only"
    """Only Basic256Sha256 Sign and SignAndEncrypt."""


OPCUA_SCHEMA = Record(
    fields={
        "enabled": Scalar("bool", default=False, doc="start the server with `plc run`"),
        "host": Scalar("str", default="127.0.0.1", doc="interface to listen on"),
        "port": Scalar("int", default=DEFAULT_PORT, minimum=0, maximum=65535,
                       doc="TCP port (0 picks a free one)"),
        "users_file": Scalar("path", doc="users allowed to write (plc opcua-user add)"),
        "update_interval_ms": Scalar("float", minimum=1.0, maximum=10_000.0,
                                     doc="how often the server looks for a new snapshot "
                                         "(default: a quarter of plc.snapshot_interval_ms)"),
        "security": Scalar("str", default="none", choices=tuple(m.value for m in SecurityMode),
                           doc="endpoints: none, basic256sha256 (plus none), "
                               "basic256sha256_only"),
        "pki_dir": Scalar("str", default="opcua_pki",
                          doc="where the server's self-signed certificate and key are "
                              "created on first start"),
        "diagnostics_interval_ms": Scalar("float", default=500.0, minimum=10.0,
                                          maximum=60_000.0,
                                          doc="how often status, tasks and faults are read"),
    },
    doc="OPC UA server of the process image",
)
"""Schema of the ``opcua:`` section."""


@dataclass(frozen=True)
class OpcUaSettings:
    """What the OPC UA server needs besides the PLC view.

    Parameters
    ----------
    project_name
        Names the namespace ``urn:capsule-plc:<project_name>`` and the top object.
    host, port
        Where to listen; port 0 picks a free one.
    users_file
        YAML file of users allowed to write and command (hashed passwords); ``None``
        for a read-only server.
    update_interval_s
        Period at which the server looks for a new snapshot (s); each new one is
        copied once. Shorter than the snapshot interval keeps values fresh: a new
        snapshot waits at most this long.
    snapshot_interval_s
        The PLC's snapshot interval (s): the fastest values change, advertised as
        every variable's MinimumSamplingInterval.
    security
        Endpoints offered.
    pki_dir
        Folder of the server's certificate (``server_cert.der``) and private key
        (``server_key.pem``, mode 0600), created on first start when ``security``
        is not ``NONE``.
    diagnostics_interval_s
        Period at which status, task statistics and faults are read (s).
    """

    project_name: str = "plc"
    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    users_file: Path | None = None
    update_interval_s: float = 0.0125
    diagnostics_interval_s: float = 0.5
    snapshot_interval_s: float = 0.05
    security: SecurityMode = SecurityMode.NONE
    pki_dir: Path = Path("opcua_pki")

    @property
    def namespace_uri(self) -> str:
        """Application URI and namespace of the PLC's nodes."""
        return f"urn:capsule-plc:{self.project_name}"

    @classmethod
    def from_settings(
        cls, section: dict[str, Any], project_name: str, address: str | None = None,
        snapshot_interval_s: float = 0.05,
    ) -> OpcUaSettings:
        """Settings from the ``opcua:`` section, ``--opcua HOST:PORT`` taking precedence.

        ``update_interval_ms`` defaults to a quarter of the PLC's
        ``snapshot_interval_s``: a new snapshot then waits at most that long.

        Raises
        ------
        runtime.errors.ConfigError
            ``address`` is not ``HOST:PORT`` with a port in 0..65535.
        """
        host = str(section.get("host") or "127.0.0.1")
        port = int(section.get("port", DEFAULT_PORT))
        if address is not None:
            host, port = parse_address(address, host)
        users = section.get("users_file")
        return cls(
            project_name=project_name,
            host=host,
            port=port,
            users_file=Path(users) if users else None,
            update_interval_s=(float(section["update_interval_ms"]) / 1e3
                               if section.get("update_interval_ms") is not None
                               else snapshot_interval_s / 4),
            snapshot_interval_s=snapshot_interval_s,
            security=SecurityMode(section.get("security") or "none"),
            pki_dir=Path(section.get("pki_dir") or "opcua_pki"),
            diagnostics_interval_s=float(section.get("diagnostics_interval_ms", 500.0)) / 1e3,
        )


def parse_address(address: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """``HOST:PORT``, ``[::1]:PORT`` or ``:PORT`` as (host, port).

    Raises
    ------
    runtime.errors.ConfigError
        Not of that form, or the port is outside 0..65535.
    """
    host, _, port_s = address.rpartition(":")
    host = host.strip("[]") or default_host
    try:
        port = int(port_s)
        if not 0 <= port <= 65535:
            raise ValueError(port)
    except ValueError:
        raise ConfigError([f"--opcua:1:1: opcua: expected HOST:PORT with a port in 0..65535, "
                           f"found {address!r}"]) from None
    return host, port
