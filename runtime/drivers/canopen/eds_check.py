"""What ``plc validate`` checks of a CANopen master's EDS files, without bus traffic.

The master reads each drive's EDS and plans its configuration (PDO mappings, the
CiA 402 objects, heartbeat and SYNC writes, user SDOs) when it opens; the same steps
run here at validation, so a project that validates does not stop at ``open`` on an
EDS that is missing, not an EDS, or lacks a mapped object.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.drivers.canopen.sdo_configuration import plan_drive
from runtime.drivers.canopen.settings import DRIVE_SCHEMA, parse_settings
from runtime.errors import DriverError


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
