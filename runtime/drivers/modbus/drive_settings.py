"""Settings of the Modbus CiA 402 drives: the schema, its checks, the declared roles and
the per-drive records built from them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.drivers.cia402.roles import DriveVariables, declare_drive_variables
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.drivers.modbus.drive_record import ModbusDrive
from runtime.drivers.modbus.drive_register_map import (
    PP_OBJECTS,
    PV_OBJECTS,
    REGISTER_MAP_NODE,
    DriveObject,
    DriveRegisterMap,
    validate_register_map,
)
from runtime.drivers.modbus.link_health import LinkHealth
from runtime.drivers.modbus.transport import TRANSPORT_FIELDS, TransportSettings
from runtime.errors import ConfigError
from runtime.process_image import ProcessImage, Variable
from runtime.schema import AnyOf, MapOf, Record, Scalar

MODES_OF_OPERATION = {"csp": 8, "pp": 1, "pv": 3}
"""Value of 0x6060 for each supported mode."""
PROFILE_WRITES: dict[str, tuple[DriveObject, ...]] = {
    "csp": (), "pp": PP_OBJECTS, "pv": PV_OBJECTS}
"""The profile objects written every cycle in each mode (from the drive's roles)."""

_MAP_NODE = AnyOf(
    (Scalar("str"), REGISTER_MAP_NODE),
    doc="shipped map name (resolved by the loader) or an inline map",
)

_ENDPOINT_FIELDS = {k: TRANSPORT_FIELDS[k] for k in ("host", "port", "timeout_ms", "retries")}

DRIVE_SCHEMA = Record(
    {
        "device_id": Scalar("int", default=1, minimum=0, maximum=255, doc="Modbus unit id"),
        "host": Scalar("str", doc="overrides the device's host"),
        "port": Scalar("int", minimum=0, maximum=65535, doc="overrides the device's port"),
        "register_map": AnyOf(_MAP_NODE.options, doc="overrides the device's register map"),
    },
    doc="one drive",
)

MODBUS_DRIVES_SCHEMA = Record(
    {
        **{k: TRANSPORT_FIELDS[k] for k in ("host", "port", "reconnect_ms")},
        **{k: v for k, v in _ENDPOINT_FIELDS.items() if k not in ("host", "port")},
        "register_map": _MAP_NODE,
        "mode": Scalar("str", default="csp", choices=tuple(MODES_OF_OPERATION)),
        "fault_after_missed_cycles": Scalar(
            "int",
            default=2,
            minimum=1,
            maximum=3,
            doc="consecutive unanswered cycles after which a drive is lost",
        ),
        "stale_after_ms": Scalar(
            "float", default=100.0, minimum=0.0, doc="age (ms) beyond which inputs are BAD"
        ),
        "enable_timeout_cycles": Scalar(
            "int", default=50, minimum=1, doc="cycles a drive may refuse to enable"
        ),
        "drives": MapOf(DRIVE_SCHEMA, min_items=1, doc="drive name -> settings"),
    },
    required=("drives", "register_map"),
    doc="CiA 402 drives on Modbus TCP",
)
"""Schema of a ``modbus_drives`` device's settings."""


def register_map_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Problems of every register map (device-level and per-drive overrides).

    Key paths are relative to the device settings, e.g.
    ``register_map.objects.statusword.address``.
    """
    issues: list[tuple[str, str]] = []
    maps: list[tuple[str, Any]] = []
    if "register_map" in settings:
        maps.append(("register_map", settings["register_map"]))
    drives = settings.get("drives")
    if isinstance(drives, Mapping):
        maps += [(f"drives.{n}.register_map", spec["register_map"])
                 for n, spec in drives.items()
                 if isinstance(spec, Mapping) and "register_map" in spec]
    for prefix, reg_map in maps:
        if isinstance(reg_map, str):
            issues.append((prefix, f"expected a register map, found the unresolved name "
                                   f"{reg_map!r}"))
            continue
        issues += [(f"{prefix}.{p}" if p else prefix, m)
                   for p, m in validate_register_map(reg_map)]
    return issues


def drive_variables(name: str, settings: Mapping[str, Any]) -> list[Variable]:
    """The CiA 402 roles of every drive: ``<name>.<drive>.<role>``."""
    drives = settings.get("drives")
    if not isinstance(drives, Mapping) or not drives:
        raise ConfigError(
            [f"{name}.drives: expected a mapping of drive names, found {drives!r}"]
        )
    out: list[Variable] = []
    for drive in drives:
        out.extend(declare_drive_variables(name, str(drive)))
    return out


def drives_of(name: str, resolved: Mapping[str, Any], image: ProcessImage) -> list[ModbusDrive]:
    """One record per drive of the resolved settings, its roles found in ``image``.

    Raises
    ------
    ConfigError
        Every drive whose register map is unresolved or does not place the objects the
        mode writes.
    """
    drives: list[ModbusDrive] = []
    issues: list[str] = []
    for drive_name, spec in resolved["drives"].items():
        path = f"{name}.drives.{drive_name}"
        raw_map = spec.get("register_map") or resolved["register_map"]
        if isinstance(raw_map, str):
            issues.append(
                f"{path}.register_map: map {raw_map!r} must be resolved to a mapping by the "
                "project loader (io_config.register_map_files.load_register_map)"
            )
            continue
        try:
            reg_map = DriveRegisterMap(raw_map, PROFILE_WRITES[resolved["mode"]])
        except ValueError as err:
            issues.append(f"{path}.register_map: {err}")
            continue
        transport = TransportSettings(
            host=str(spec.get("host") or resolved["host"]),
            port=int(spec["port"] if spec.get("port") is not None else resolved["port"]),
            device_id=int(spec["device_id"]),
            timeout_ms=float(resolved["timeout_ms"]),
            retries=int(resolved["retries"]),
            reconnect_ms=float(resolved["reconnect_ms"]),
        )
        roles = DriveVariables.resolve(image, name, str(drive_name))
        drives.append(ModbusDrive(
            name=str(drive_name),
            transport=transport,
            reg_map=reg_map,
            raw_map=raw_map,
            roles=roles,
            sup=DriveSupervision(
                f"{name}.{drive_name}", roles,
                enable_timeout_cycles=int(resolved["enable_timeout_cycles"]),
            ),
            health=LinkHealth(float(resolved["stale_after_ms"]) / 1000.0,
                              int(resolved["fault_after_missed_cycles"])),
        ))
    if issues:
        raise ConfigError(issues)
    return drives
