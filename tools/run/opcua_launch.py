"""Start the OPC UA server of a project, for ``plc run`` or a communication process."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hmi.comm.host import CommProcessHost, SnapshotSource
from hmi.comm.server_spec import ServerSpec
from hmi.opcua.settings import OpcUaSettings


def opcua_settings(project: Any, address: str | None, config: str) -> OpcUaSettings | None:
    """The server's settings, or ``None`` when neither ``address`` nor ``opcua.enabled``.

    Parameters
    ----------
    project
        The loaded project (``io_config.project.Project``).
    address
        ``--opcua HOST:PORT``, overriding the section's host and port.
    config
        Path of the project file: names the namespace when the project has no name.

    Raises
    ------
    runtime.errors.ConfigError
        ``address`` is not ``HOST:PORT`` (exit 2).
    """
    section = project.section("opcua")
    if address is None and not section.get("enabled", False):
        return None
    name = str((project.data.get("project") or {}).get("name") or Path(config).stem)
    snapshot_ms = float(project.section("plc").get("snapshot_interval_ms") or 50.0)
    return OpcUaSettings.from_settings(section, name, address, snapshot_ms / 1e3)


def start_opcua(plc: SnapshotSource, project: Any, address: str | None, config: str
                ) -> CommProcessHost | None:
    """Start the server in a process of its own, when asked, and print its endpoint.

    As the HMI: the server reads the PLC's snapshots from shared memory and sends
    writes and method calls back to the PLC process, so no client, however many
    monitored items it holds, runs Python in the cycle's interpreter. A killed server
    process is reported (WARNING) and restarted.

    Returns
    -------
    The host of the server's process, or ``None`` when OPC UA is not asked for.

    Raises
    ------
    runtime.errors.ConfigError
        Bad ``--opcua`` address or users file (exit 2).
    runtime.errors.PlcError
        The address cannot be bound: one line, exit 1.
    """
    settings = opcua_settings(project, address, config)
    if settings is None:
        return None
    host = CommProcessHost(plc, [ServerSpec("opcua", "hmi.opcua.server:make_opcua_server",
                                            {"settings": settings})], name="opcua")
    info = host.start()
    url = info.get("opcua", {}).get("url", f"opc.tcp://{settings.host}:{settings.port}/")
    print(f"plc: OPC UA at {url} (namespace {settings.namespace_uri}"
          + (", anonymous read-only: no users_file" if settings.users_file is None else "")
          + ")", file=sys.stderr)
    return host
