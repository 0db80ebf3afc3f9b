"""Settings of the CANopen master: the YAML schema and their typed, defaulted form."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from runtime.drivers.canopen.object_dictionary import ObjectRef
from runtime.drivers.cia402.objects import Cia402Object
from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import ConfigError
from runtime.schema import AnyOf, ListOf, MapOf, Record, Scalar

DEFAULT_RPDO: tuple[ObjectRef, ...] = (int(Cia402Object.CONTROLWORD),
                                       int(Cia402Object.TARGET_POSITION))
DEFAULT_TPDO: tuple[ObjectRef, ...] = (int(Cia402Object.STATUSWORD),
                                       int(Cia402Object.POSITION_ACTUAL))
CSP_MODE = 8


PP_MODE = 1
PV_MODE = 3


class DriveMode(Enum):
    """Modes of operation the master can run (value: 0x6060 code)."""

    CSP = CSP_MODE
    PP = PP_MODE
    """Profile position: the drive's own profile generator, set-points handed over
    with controlword bits 4/5 (a PLCopen axis in ``mode: pp``)."""
    PV = PV_MODE
    """Profile velocity: the drive ramps to the target velocity 0x60FF (a PLCopen axis
    in ``mode: pv``)."""


class Profile(Enum):
    """Device profile of a node (value: the profile number in the low 16 bits of 0x1000)."""

    CIA402 = 402
    """Drive: the master runs the CiA 402 state machine in CSP."""
    CIA401 = 401
    """Generic I/O module: digital and analog channels as variables."""
    NONE = 0
    """Any node: only the mapped objects, no profile behaviour."""

    @classmethod
    def named(cls, text: str) -> Profile:
        """``"cia402"``, ``"cia401"`` or ``"none"``."""
        return {"cia402": cls.CIA402, "cia401": cls.CIA401, "none": cls.NONE}[text]


class NmtReset(Enum):
    """Which NMT reset the master sends before configuring."""

    NODE = "node"
    COMMUNICATION = "communication"


_OBJECT_REF = AnyOf((Scalar("int", minimum=0, maximum=0xFFFF), Scalar("str")),
                    doc="object index (0x6040), 'index.sub' text or EDS parameter name")

MAX_PDOS = 4
"""PDOs per direction the master configures (the predefined connection set)."""

OBJECT_MAPPING_SCHEMA = Record(
    {
        "object": _OBJECT_REF,
        "variable": Scalar("str", doc="variable name under <device>.<node> (default: the "
                                      "EDS parameter name in snake_case)"),
        "type": Scalar("str", doc="IEC type of the variable (default: from the EDS data "
                                  "type); must hold every value of the object"),
        "address": Scalar("str", doc="IEC direct address, e.g. %IW10 (TPDO) or %QW4 (RPDO)"),
        "bits": MapOf(Scalar("int", minimum=0, maximum=63),
                      doc="BOOL variables from bits of the object (name -> bit number), "
                          "e.g. the channels of a CiA 401 8-bit digital group"),
    },
    required=("object",),
    doc="one mapped object and the variable it feeds",
)

PDO_SCHEMA = Record(
    {
        "objects": ListOf(AnyOf((OBJECT_MAPPING_SCHEMA, _OBJECT_REF),
                                doc="an object (0x606C, '0x6401.1', EDS name) or "
                                    "{object, variable, type, address}"), min_items=1,
                          max_items=8, doc="mapped objects in frame order (64 bits at most)"),
        "transmission_type": Scalar("int", default=1, minimum=0, maximum=255,
                                    doc="1..240: every n-th SYNC; 254/255: event-driven"),
        "inhibit_time_ms": Scalar("float", default=0.0, minimum=0.0, maximum=6553.5,
                                  doc="TPDO minimum spacing, written to 0x18xx.3 (0.1 ms units)"),
        "event_timer_ms": Scalar("int", default=0, minimum=0, maximum=65535,
                                 doc="TPDO event timer, written to 0x18xx.5 (0 = off)"),
        "cob_id": Scalar("int", minimum=1, maximum=0x7FF,
                         doc="COB-ID (default: the predefined connection set)"),
    },
    required=("objects",),
    doc="one PDO",
)

IDENTITY_SCHEMA = Record(
    {
        "device_type": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                              doc="expected 0x1000 (default: the EDS value's profile)"),
        "vendor_id": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                            doc="expected 0x1018.1 (default: EDS VendorNumber)"),
        "product_code": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                               doc="expected 0x1018.2 (default: EDS ProductNumber)"),
        "revision": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                           doc="expected 0x1018.3 (not checked when absent)"),
        "serial": Scalar("int", minimum=0, maximum=0xFFFFFFFF,
                         doc="expected 0x1018.4 (not checked when absent)"),
    },
    doc="what the node must report before it is configured",
)

DRIVE_SCHEMA = Record(
    {
        "node_id": Scalar("int", minimum=1, maximum=127, doc="CANopen node id"),
        "eds": Scalar("path", doc="EDS file, relative to the project file's folder"),
        "profile": Scalar("str", choices=("cia402", "cia401", "none"),
                          doc="device profile (default: cia402 under drives, none under nodes)"),
        "mandatory": Scalar("bool", default=True,
                            doc="false: missing at boot is a WARNING, configured on boot-up"),
        "identity": IDENTITY_SCHEMA,
        "rpdos": ListOf(PDO_SCHEMA, max_items=MAX_PDOS, doc="RPDO1..4 (master to node)"),
        "tpdos": ListOf(PDO_SCHEMA, max_items=MAX_PDOS, doc="TPDO1..4 (node to master)"),
        "input_address": Scalar("int", minimum=0, doc="first %I byte of the TPDO variables "
                                                      "without an address (consecutive)"),
        "output_address": Scalar("int", minimum=0, doc="first %Q byte of the RPDO variables "
                                                       "without an address (consecutive)"),
        "mode": Scalar("str", default="csp", choices=("csp", "pp", "pv"),
                       doc="mode of operation: csp (cyclic synchronous position), pp "
                           "(profile position) or pv (profile velocity), for an axis in "
                           "the same mode"),
        "heartbeat_ms": Scalar("int", default=10, minimum=0, maximum=65535,
                               doc="producer heartbeat time written to 0x1017 (0 = off)"),
        "rpdo": ListOf(_OBJECT_REF, min_items=1, max_items=8,
                       doc="RPDO1 objects (short form of rpdos[0].objects)"),
        "tpdo": ListOf(_OBJECT_REF, min_items=1, max_items=8,
                       doc="TPDO1 objects (short form of tpdos[0].objects)"),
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
    doc="one CANopen node",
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
        "heartbeat_producer_ms": Scalar("int", default=0, minimum=0, maximum=65535,
                                        doc="the master's own heartbeat period (0 = off)"),
        "master_node_id": Scalar("int", default=127, minimum=1, maximum=127,
                                 doc="node id of the master's heartbeat (0x700 + id)"),
        "sdo_channels": ListOf(Scalar("str"), max_items=16,
                               doc="names of SDO request channels for SdoTransfer blocks "
                                   "(variables <device>.<channel>.*)"),
        "drives": MapOf(DRIVE_SCHEMA, doc="node name -> node (profile cia402 by default)"),
        "nodes": MapOf(DRIVE_SCHEMA, doc="node name -> node (profile none by default)"),
    },
    doc="CANopen master: CiA 402 drives and any other nodes",
)


@dataclass(frozen=True)
class ExtraSdo:
    """One user SDO download."""

    ref: ObjectRef
    subindex: int
    value: Any


@dataclass(frozen=True)
class ObjectMapping:
    """One mapped object of a PDO and the variable it feeds or drains.

    Attributes
    ----------
    ref
        Index, ``"index.sub"`` text or EDS parameter name.
    variable
        Name under ``<device>.<node>``; None for the default (EDS name in snake_case).
    iec_type
        IEC type name; None for the default from the EDS data type.
    address
        IEC direct address text, or None.
    """

    ref: ObjectRef
    variable: str | None = None
    iec_type: str | None = None
    address: str | None = None
    bits: tuple[tuple[str, int], ...] = ()
    """BOOL variables from bits of the object: (name, bit number)."""


@dataclass(frozen=True)
class PdoSettings:
    """One PDO of a node (see :data:`PDO_SCHEMA`); times in ms."""

    objects: tuple[ObjectMapping, ...]
    transmission_type: int = 1
    inhibit_time_ms: float = 0.0
    event_timer_ms: int = 0
    cob_id: int | None = None
    key: str = ""
    """Key path of the PDO relative to the node (``tpdos[1]`` or ``tpdo``)."""

    @property
    def refs(self) -> tuple[ObjectRef, ...]:
        """The object references in frame order."""
        return tuple(o.ref for o in self.objects)


@dataclass(frozen=True)
class Identity:
    """Expected identity of a node; None fields come from the EDS or are not checked."""

    device_type: int | None = None
    vendor_id: int | None = None
    product_code: int | None = None
    revision: int | None = None
    serial: int | None = None


@dataclass(frozen=True)
class DriveSettings:
    """Typed settings of one node (see :data:`DRIVE_SCHEMA`)."""

    name: str
    node_id: int
    eds: Path
    mode: DriveMode
    heartbeat_ms: int
    rpdos: tuple[PdoSettings, ...]
    tpdos: tuple[PdoSettings, ...]
    following_error_window: int | None
    following_error_timeout_ms: int | None
    enable_timeout_ms: float
    sdo: tuple[ExtraSdo, ...]
    profile: Profile = Profile.CIA402
    mandatory: bool = True
    identity: Identity = Identity()
    input_address: int | None = None
    output_address: int | None = None
    group: str = "drives"
    """Settings key holding the node (``drives`` or ``nodes``), for error paths."""

    @property
    def key(self) -> str:
        """Key path of the node relative to the device (``drives.winch1``)."""
        return f"{self.group}.{self.name}"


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
    heartbeat_producer_ms: int = 0
    master_node_id: int = 127
    sdo_channels: tuple[str, ...] = ()


def _object(raw: Any) -> ObjectMapping:
    if isinstance(raw, Mapping):
        bits = tuple((str(n), int(b)) for n, b in (raw.get("bits") or {}).items())
        return ObjectMapping(raw["object"], raw.get("variable"), raw.get("type"),
                             raw.get("address"), bits)
    return ObjectMapping(raw)


def _pdo(raw: Mapping[str, Any], key: str) -> PdoSettings:
    return PdoSettings(
        objects=tuple(_object(o) for o in raw["objects"]),
        transmission_type=int(raw["transmission_type"]),
        inhibit_time_ms=float(raw["inhibit_time_ms"]),
        event_timer_ms=int(raw["event_timer_ms"]),
        cob_id=raw.get("cob_id"),
        key=key,
    )


def _pdos(raw: Mapping[str, Any], short: str, long: str, profile: Profile,
          default: tuple[ObjectRef, ...], node: str) -> tuple[PdoSettings, ...]:
    if raw.get(short) and raw.get(long):
        raise ConfigError([f"{node}.{short}: give {short!r} (PDO1 objects) or {long!r}, "
                           "not both"])
    if raw.get(long):
        return tuple(_pdo(p, f"{long}[{k}]") for k, p in enumerate(raw[long]))
    if raw.get(short):
        return (PdoSettings(tuple(_object(o) for o in raw[short]), key=short),)
    if profile is Profile.CIA402:
        return (PdoSettings(tuple(ObjectMapping(r) for r in default), key=short),)
    return ()


def _identity(raw: Mapping[str, Any] | None) -> Identity:
    raw = raw or {}
    return Identity(**{k: raw.get(k) for k in IDENTITY_SCHEMA.fields})


def _drive(name: str, raw: Mapping[str, Any], group: str = "drives") -> DriveSettings:
    """One node from its resolved settings (defaults filled in)."""
    profile = Profile.named(str(raw.get("profile")
                                or ("cia402" if group == "drives" else "none")))
    extra = tuple(ExtraSdo(e["index"], int(e.get("subindex", 0)), e["value"])
                  for e in raw.get("sdo") or ())
    return DriveSettings(
        name=name,
        node_id=int(raw["node_id"]),
        eds=Path(str(raw["eds"])),
        mode=DriveMode[str(raw["mode"]).upper()],
        heartbeat_ms=int(raw["heartbeat_ms"]),
        rpdos=_pdos(raw, "rpdo", "rpdos", profile, DEFAULT_RPDO, f"{group}.{name}"),
        tpdos=_pdos(raw, "tpdo", "tpdos", profile, DEFAULT_TPDO, f"{group}.{name}"),
        following_error_window=raw.get("following_error_window"),
        following_error_timeout_ms=raw.get("following_error_timeout_ms"),
        enable_timeout_ms=float(raw["enable_timeout_ms"]),
        sdo=extra,
        profile=profile,
        mandatory=bool(raw["mandatory"]),
        identity=_identity(raw.get("identity")),
        input_address=raw.get("input_address"),
        output_address=raw.get("output_address"),
        group=group,
    )


def parse_settings(settings: Mapping[str, Any]) -> MasterSettings:
    """Typed settings with the schema's defaults filled in.

    The settings are resolved against :data:`MASTER_SCHEMA` by the resolver every
    driver uses (:func:`runtime.drivers.settings_resolver.resolve_settings`), so that
    a master built in code is checked like one built from YAML.

    Raises
    ------
    ConfigError
        Naming every key path that is wrong, no node at all, or two nodes on one
        node id.
    """
    resolved = resolve_settings(MASTER_SCHEMA, settings)
    drives: list[DriveSettings] = []
    for group in ("drives", "nodes"):
        raw = resolved.get(group) or {}
        drives += [_drive(str(n), d, group) for n, d in raw.items()]
    if not drives:
        raise ConfigError(["drives: canopen settings need at least one entry under "
                           "'drives' or 'nodes'"])
    seen: dict[int, str] = {}
    names: dict[str, str] = {}
    issues = []
    for d in drives:
        if d.node_id in seen:
            issues.append(f"{d.key}.node_id: nodes {seen[d.node_id]!r} and {d.name!r} share "
                          f"node id {d.node_id}")
        if d.name in names:
            issues.append(f"{d.key}: node name {d.name!r} is used under both drives and nodes")
        seen[d.node_id] = d.name
        names[d.name] = d.group
    channels = tuple(str(c) for c in resolved.get("sdo_channels") or ())
    for k, c in enumerate(channels):
        if not c.isidentifier() or c in names or c in channels[:k]:
            issues.append(f"sdo_channels[{k}]: expected a new name of letters, digits and "
                          f"'_' (not a node's), found {c!r}")
    if issues:
        raise ConfigError(issues)
    return MasterSettings(
        interface=str(resolved["interface"]),
        channel=str(resolved["channel"]),
        bitrate=int(resolved["bitrate"]),
        sync_period_ms=float(resolved["sync_period_ms"]),
        sync_cob_id=int(resolved["sync_cob_id"]),
        boot_timeout_ms=int(resolved["boot_timeout_ms"]),
        sdo_timeout_ms=int(resolved["sdo_timeout_ms"]),
        heartbeat_consumer_ms=int(resolved["heartbeat_consumer_ms"]),
        tpdo_timeout_cycles=int(resolved["tpdo_timeout_cycles"]),
        nmt_reset=NmtReset(str(resolved["nmt_reset"])),
        drives=tuple(drives),
        heartbeat_producer_ms=int(resolved["heartbeat_producer_ms"]),
        master_node_id=int(resolved["master_node_id"]),
        sdo_channels=channels,
    )
