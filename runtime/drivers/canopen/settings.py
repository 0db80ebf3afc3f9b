"""Settings of the CANopen master: the YAML schema and their typed, defaulted form."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from runtime.drivers.canopen.object_dictionary import ObjectRef
from runtime.errors import DriverError
from runtime.schema import AnyOf, ListOf, MapOf, Record, Scalar

DEFAULT_RPDO: tuple[ObjectRef, ...] = (0x6040, 0x607A)
DEFAULT_TPDO: tuple[ObjectRef, ...] = (0x6041, 0x6064)
CSP_MODE = 8


class DriveMode(Enum):
    """Modes of operation the master can run (value: 0x6060 code)."""

    CSP = CSP_MODE


class NmtReset(Enum):
    """Which NMT reset the master sends before configuring."""

    NODE = "node"
    COMMUNICATION = "communication"


_OBJECT_REF = AnyOf((Scalar("int", minimum=0, maximum=0xFFFF), Scalar("str")),
                    doc="object index (0x6040), 'index.sub' text or EDS parameter name")

DRIVE_SCHEMA = Record(
    {
        "node_id": Scalar("int", minimum=1, maximum=127, doc="CANopen node id"),
        "eds": Scalar("path", doc="EDS file, relative to the project file's folder"),
        "mode": Scalar("str", default="csp", choices=("csp",), doc="mode of operation"),
        "heartbeat_ms": Scalar("int", default=10, minimum=0, maximum=65535,
                               doc="producer heartbeat time written to 0x1017 (0 = off)"),
        "rpdo": ListOf(_OBJECT_REF, min_items=2, max_items=8,
                       doc="RPDO1 mapping; must include 0x6040 and 0x607A"),
        "tpdo": ListOf(_OBJECT_REF, min_items=2, max_items=8,
                       doc="TPDO1 mapping; must include 0x6041 and 0x6064"),
        "following_error_window": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                                         doc="counts, written to 0x6065 when given"),
        "following_error_timeout_ms": Scalar("int", minimum=0, maximum=65535,
                                             doc="written to 0x6066 when given"),
        "enable_timeout_ms": Scalar("float", default=500.0, minimum=1.0,
                                    doc="time one enable step may take before enable_refused"),
        "sdo": ListOf(Record({"index": _OBJECT_REF,
                              "subindex": Scalar("int", default=0, minimum=0, maximum=255),
                              "value": Scalar("any")},
                             required=("index", "value")),
                      doc="extra SDO downloads after the standard configuration"),
    },
    required=("node_id", "eds"),
    doc="one CiA 402 drive",
)

MASTER_SCHEMA = Record(
    {
        "interface": Scalar("str", default="virtual",
                            doc="python-can interface: virtual, socketcan, pcan, kvaser, "
                                "udp_multicast, ..."),
        "channel": Scalar("str", default="plc_can0", doc="python-can channel"),
        "bitrate": Scalar("int", default=1_000_000, minimum=10_000, maximum=1_000_000),
        "sync_period_ms": Scalar("float", default=10.0, minimum=0.1,
                                 doc="SYNC period; equals the owning task's interval"),
        "sync_cob_id": Scalar("int", default=0x80, minimum=1, maximum=0x7FF),
        "boot_timeout_ms": Scalar("int", default=2000, minimum=1),
        "sdo_timeout_ms": Scalar("int", default=300, minimum=1),
        "heartbeat_consumer_ms": Scalar("int", default=25, minimum=0,
                                        doc="a drive silent this long is lost (0 = off)"),
        "tpdo_timeout_cycles": Scalar("int", default=2, minimum=1,
                                      doc="cycles without TPDO before pdo_timeout"),
        "nmt_reset": Scalar("str", default="node", choices=("node", "communication")),
        "drives": MapOf(DRIVE_SCHEMA, min_items=1, doc="drive name -> drive"),
    },
    required=("drives",),
    doc="CANopen master for CiA 402 drives",
)


@dataclass(frozen=True)
class ExtraSdo:
    """One user SDO download."""

    ref: ObjectRef
    subindex: int
    value: Any


@dataclass(frozen=True)
class DriveSettings:
    """Typed settings of one drive (see :data:`DRIVE_SCHEMA`)."""

    name: str
    node_id: int
    eds: Path
    mode: DriveMode
    heartbeat_ms: int
    rpdo: tuple[ObjectRef, ...]
    tpdo: tuple[ObjectRef, ...]
    following_error_window: int | None
    following_error_timeout_ms: int | None
    enable_timeout_ms: float
    sdo: tuple[ExtraSdo, ...]


@dataclass(frozen=True)
class MasterSettings:
    """Typed settings of the master (see :data:`MASTER_SCHEMA`)."""

    interface: str
    channel: str
    bitrate: int
    sync_period_ms: float
    sync_cob_id: int
    boot_timeout_ms: int
    sdo_timeout_ms: int
    heartbeat_consumer_ms: int
    tpdo_timeout_cycles: int
    nmt_reset: NmtReset
    drives: tuple[DriveSettings, ...]


def _get(settings: Mapping[str, Any], schema: Record, key: str) -> Any:
    node = schema.fields[key]
    value = settings.get(key)
    if value is None and isinstance(node, Scalar):
        return node.default
    return value


def _drive(name: str, raw: Mapping[str, Any]) -> DriveSettings:
    for key in DRIVE_SCHEMA.required:
        if key not in raw:
            raise DriverError(f"drive {name!r}: missing key {key!r}")
    unknown = sorted(set(raw) - set(DRIVE_SCHEMA.fields))
    if unknown:
        raise DriverError(f"drive {name!r}: unknown keys {unknown}")
    rpdo = raw.get("rpdo")
    tpdo = raw.get("tpdo")
    extra = tuple(ExtraSdo(e["index"], int(e.get("subindex", 0)), e["value"])
                  for e in raw.get("sdo") or ())
    return DriveSettings(
        name=name,
        node_id=int(raw["node_id"]),
        eds=Path(str(raw["eds"])),
        mode=DriveMode[str(_get(raw, DRIVE_SCHEMA, "mode")).upper()],
        heartbeat_ms=int(_get(raw, DRIVE_SCHEMA, "heartbeat_ms")),
        rpdo=tuple(rpdo) if rpdo else DEFAULT_RPDO,
        tpdo=tuple(tpdo) if tpdo else DEFAULT_TPDO,
        following_error_window=raw.get("following_error_window"),
        following_error_timeout_ms=raw.get("following_error_timeout_ms"),
        enable_timeout_ms=float(_get(raw, DRIVE_SCHEMA, "enable_timeout_ms")),
        sdo=extra,
    )


def parse_settings(settings: Mapping[str, Any]) -> MasterSettings:
    """Typed settings with the schema's defaults filled in.

    The project loader has already checked the schema; this repeats the checks that
    matter for callers that build settings in code.

    Raises
    ------
    DriverError
        On a missing drive key, an unknown key, or two drives on one node id.
    """
    unknown = sorted(set(settings) - set(MASTER_SCHEMA.fields))
    if unknown:
        raise DriverError(f"unknown canopen settings keys {unknown}")
    drives_raw = settings.get("drives") or {}
    if not drives_raw:
        raise DriverError("canopen settings need at least one entry under 'drives'")
    drives = tuple(_drive(str(n), d) for n, d in drives_raw.items())
    seen: dict[int, str] = {}
    for d in drives:
        if d.node_id in seen:
            raise DriverError(f"drives {seen[d.node_id]!r} and {d.name!r} share node id "
                              f"{d.node_id}")
        seen[d.node_id] = d.name

    def g(key: str) -> Any:
        return _get(settings, MASTER_SCHEMA, key)

    return MasterSettings(
        interface=str(g("interface")),
        channel=str(g("channel")),
        bitrate=int(g("bitrate")),
        sync_period_ms=float(g("sync_period_ms")),
        sync_cob_id=int(g("sync_cob_id")),
        boot_timeout_ms=int(g("boot_timeout_ms")),
        sdo_timeout_ms=int(g("sdo_timeout_ms")),
        heartbeat_consumer_ms=int(g("heartbeat_consumer_ms")),
        tpdo_timeout_cycles=int(g("tpdo_timeout_cycles")),
        nmt_reset=NmtReset(str(g("nmt_reset"))),
        drives=drives,
    )
