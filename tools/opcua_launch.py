"""Start the OPC UA server of a project, for ``plc run`` or a communication process."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hmi.opcua import OpcUaServer, OpcUaSettings, make_opcua_server
from hmi.plc_view import PlcView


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
    return OpcUaSettings.from_section(section, name, address, snapshot_ms / 1e3)


def start_opcua(view: PlcView, project: Any, address: str | None, config: str
                ) -> OpcUaServer | None:
    """Start the server when asked and print its endpoint; else ``None``.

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
    server = make_opcua_server(view, settings)
    server.start()
    print(f"plc: OPC UA at {server.url} (namespace {settings.namespace_uri}"
          + (", anonymous read-only: no users_file" if settings.users_file is None else "")
          + ")", file=sys.stderr)
    return server
