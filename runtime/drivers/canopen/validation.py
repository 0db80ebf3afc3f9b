"""What ``plc validate`` checks of a ``canopen`` device, and the variables it declares.

Everything here reads the nodes' EDS files but touches no bus, so that a project that
validates is one that the master can configure (the same resolution as at open).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.drivers.canopen.node_mapping import NodeMapping, map_node
from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.drivers.canopen.sdo_channel import sdo_channel_variables
from runtime.drivers.canopen.sdo_configuration import eds_profile_issue, heartbeat_issue
from runtime.drivers.canopen.settings import DriveSettings, MasterSettings, Profile
from runtime.drivers.cia402.roles import declare_drive_variables
from runtime.errors import ConfigError, DriverError
from runtime.process_image import Variable
from runtime.schema_walk import SCHEMA_MESSAGE_STARTS

Issue = tuple[str, str]



def _node_mapping(device: str, node: DriveSettings) -> tuple[NodeMapping | None, list[Issue]]:
    try:
        od = load_eds(node.eds, node.node_id)
    except DriverError as err:
        return None, [(f"{node.key}.eds", str(err))]
    problem = eds_profile_issue(od, node)
    if problem is not None:
        return None, [(f"{node.key}.profile" if node.profile is not Profile.CIA402
                       else f"{node.key}.eds", problem)]
    mapping, issues = map_node(od, device, node)
    return mapping, issues


def check_master_settings(settings: Mapping[str, Any]) -> list[Issue]:
    """Every problem of the nodes' EDS files and PDO mappings, with key paths.

    Returns
    -------
    list of (key path relative to the device, message)
    """
    try:
        config = MasterSettings.from_settings(settings)
    except ConfigError as err:
        # Schema mismatches were reported by the YAML check already, with their
        # location; what is left are the checks across nodes (shared node ids...).
        out = []
        for issue in err.issues:
            path, _, message = issue.partition(": ")
            if not message.startswith(SCHEMA_MESSAGE_STARTS):
                out.append((path, message))
        return out
    issues: list[Issue] = []
    for node in config.drives:
        _, found = _node_mapping("", node)
        issues += found
        problem = heartbeat_issue(node, config)
        if problem is not None:
            issues.append((f"{node.key}.heartbeat_ms", problem))
    return issues


def declare_master_variables(name: str, settings: Mapping[str, Any]) -> list[Variable]:
    """CiA 402 role variables of every drive, then the mapped objects' variables.

    A node whose EDS or mapping has problems declares only its role variables: the
    problems are reported by :func:`check_master_settings` (validate) or by the
    master's ``open`` (a project built in code).
    """
    out: list[Variable] = []
    try:
        config = MasterSettings.from_settings(settings)
    except ConfigError:
        return [v for drive in (settings.get("drives") or {})
                for v in declare_drive_variables(name, str(drive))]
    for channel in config.sdo_channels:
        out += sdo_channel_variables(name, channel)
    for node in config.drives:
        if node.profile is Profile.CIA402:
            out += declare_drive_variables(name, node.name)
        mapping, issues = _node_mapping(name, node)
        if mapping is not None and not issues:
            out += mapping.variables()
    return out
