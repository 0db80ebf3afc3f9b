"""What ``plc validate`` checks of a CANopen master before it opens, without bus traffic.

The master reads each drive's EDS and plans its configuration (PDO mappings, the
CiA 402 objects, heartbeat and SYNC writes, user SDOs) when it opens, and asks
python-can for the configured interface; the same steps run here at validation, so a
project that validates does not stop at ``open`` on an EDS that is missing, not an
EDS, or lacks a mapped object, nor on an interface name python-can does not know.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.drivers.canopen.sdo_configuration import plan_drive
from runtime.drivers.canopen.settings import DRIVE_SCHEMA, parse_settings
from runtime.errors import DriverError


def open_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Problems ``open`` would raise from the settings alone (see :func:`eds_issues`)."""
    return interface_issues(settings) + eds_issues(settings)


def interface_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """An ``interface`` python-can has no backend for (built-in or plug-in)."""
    from can.interfaces import VALID_INTERFACES

    interface = settings.get("interface", "virtual")
    if isinstance(interface, str) and interface not in VALID_INTERFACES:
        known = ", ".join(sorted(VALID_INTERFACES))
        return [("interface", f"expected a python-can interface ({known}), "
                              f"found {interface!r}")]
    return []


def eds_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Problems of every drive's EDS against its settings.

    Parameters
    ----------
    settings
        The master's schema-checked settings (``eds`` paths already resolved).

    Returns
    -------
    list of (key path relative to the device, message)
        ``drives.<name>.eds`` for an unreadable or invalid file, ``drives.<name>`` for
        an object the settings need and the EDS does not give.
    """
    drives = settings.get("drives")
    if not isinstance(drives, Mapping) or not all(
            isinstance(d, Mapping) and all(k in d for k in DRIVE_SCHEMA.required)
            for d in drives.values()):
        return []  # the schema check has reported what is missing
    try:
        config = parse_settings(settings)
    except DriverError as err:
        return [("drives", str(err))]
    issues: list[tuple[str, str]] = []
    for drive in config.drives:
        key = f"drives.{drive.name}"
        try:
            od = load_eds(drive.eds, drive.node_id)
        except DriverError as err:
            issues.append((f"{key}.eds", str(err)))
            continue
        try:
            plan_drive(od, drive, config)
        except (DriverError, ValueError, TypeError) as err:
            issues.append((key, str(err)))
    return issues
