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
from runtime.schema import AnyOf, ListOf, MapOf, Scalar
from runtime.settings_record import bind, record_schema, required_setting, setting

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
    bits
        BOOL variables from bits of the object: (name, bit number).
    """

    ref: ObjectRef = required_setting(_OBJECT_REF, key="object")
    variable: str | None = setting(Scalar(
        "str", doc="variable name under <device>.<node> (default: the EDS parameter name "
                   "in snake_case)"))
    iec_type: str | None = setting(Scalar(
        "str", doc="IEC type of the variable (default: from the EDS data type); must hold "
                   "every value of the object"), key="type")
    address: str | None = setting(Scalar(
        "str", doc="IEC direct address, e.g. %IW10 (TPDO) or %QW4 (RPDO)"))
    bits: tuple[tuple[str, int], ...] = setting(MapOf(
        Scalar("int", minimum=0, maximum=63),
        doc="BOOL variables from bits of the object (name -> bit number), e.g. the "
            "channels of a CiA 401 8-bit digital group"), bound=False, default=())


OBJECT_MAPPING_SCHEMA = record_schema(ObjectMapping,
                                      doc="one mapped object and the variable it feeds")


@dataclass(frozen=True)
class PdoSettings:
    """One PDO of a node; times in ms."""

    objects: tuple[ObjectMapping, ...] = required_setting(ListOf(
        AnyOf((OBJECT_MAPPING_SCHEMA, _OBJECT_REF),
              doc="an object (0x606C, '0x6401.1', EDS name) or {object, variable, type, "
                  "address}"),
        min_items=1, max_items=8, doc="mapped objects in frame order (64 bits at most)"),
        bound=False)
    transmission_type: int = setting(Scalar(
        "int", default=1, minimum=0, maximum=255,
        doc="1..240: every n-th SYNC; 254/255: event-driven"))
    inhibit_time_ms: float = setting(Scalar(
        "float", default=0.0, minimum=0.0, maximum=6553.5,
        doc="TPDO minimum spacing, written to 0x18xx.3 (0.1 ms units)"))
    event_timer_ms: int = setting(Scalar(
        "int", default=0, minimum=0, maximum=65535,
        doc="TPDO event timer, written to 0x18xx.5 (0 = off)"))
    cob_id: int | None = setting(Scalar(
        "int", minimum=1, maximum=0x7FF, doc="COB-ID (default: the predefined connection set)"))
    key: str = ""
    """Key path of the PDO relative to the node (``tpdos[1]`` or ``tpdo``)."""

    @property
    def refs(self) -> tuple[ObjectRef, ...]:
        """The object references in frame order."""
        return tuple(o.ref for o in self.objects)


PDO_SCHEMA = record_schema(PdoSettings, doc="one PDO")

_ID = 0xFFFFFFFF


@dataclass(frozen=True)
class Identity:
    """Expected identity of a node; None fields come from the EDS or are not checked."""

    device_type: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="expected 0x1000 (default: the EDS value's profile)"))
    vendor_id: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="expected 0x1018.1 (default: EDS VendorNumber)"))
    product_code: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="expected 0x1018.2 (default: EDS ProductNumber)"))
    revision: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="expected 0x1018.3 (not checked when absent)"))
    serial: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="expected 0x1018.4 (not checked when absent)"))


IDENTITY_SCHEMA = record_schema(Identity,
                                doc="what the node must report before it is configured")


@dataclass(frozen=True)
class ExtraSdo:
    """One user SDO download."""

    ref: ObjectRef = required_setting(_OBJECT_REF, key="index")
    value: Any = required_setting(Scalar("any"))
    subindex: int = setting(Scalar("int", default=0, minimum=0, maximum=255))


_EXTRA_SDO_SCHEMA = record_schema(ExtraSdo)


@dataclass(frozen=True)
class DriveSettings:
    """Typed settings of one node."""

    name: str
    node_id: int = required_setting(Scalar("int", minimum=1, maximum=127,
                                           doc="CANopen node id"))
    eds: Path = required_setting(Scalar(
        "path", doc="EDS file, relative to the project file's folder"))
    profile: Profile = setting(Scalar(
        "str", choices=("cia402", "cia401", "none"),
        doc="device profile (default: cia402 under drives, none under nodes)"), bound=False)
    mandatory: bool = setting(Scalar(
        "bool", default=True, doc="false: missing at boot is a WARNING, configured on boot-up"))
    identity: Identity = setting(IDENTITY_SCHEMA, bound=False)
    rpdos: tuple[PdoSettings, ...] = setting(ListOf(
        PDO_SCHEMA, max_items=MAX_PDOS, doc="RPDO1..4 (master to node)"), bound=False)
    tpdos: tuple[PdoSettings, ...] = setting(ListOf(
        PDO_SCHEMA, max_items=MAX_PDOS, doc="TPDO1..4 (node to master)"), bound=False)
    input_address: int | None = setting(Scalar(
        "int", minimum=0,
        doc="first %I byte of the TPDO variables without an address (consecutive)"))
    output_address: int | None = setting(Scalar(
        "int", minimum=0,
        doc="first %Q byte of the RPDO variables without an address (consecutive)"))
    mode: DriveMode = setting(Scalar(
        "str", default="csp", choices=("csp", "pp", "pv"),
        doc="mode of operation: csp (cyclic synchronous position), pp (profile position) "
            "or pv (profile velocity), for an axis in the same mode"))
    heartbeat_ms: int = setting(Scalar(
        "int", default=10, minimum=0, maximum=65535,
        doc="producer heartbeat time written to 0x1017 (0 = off)"))
    following_error_window: int | None = setting(Scalar(
        "int", minimum=0, maximum=_ID, doc="counts, written to 0x6065 when given"))
    following_error_timeout_ms: int | None = setting(Scalar(
        "int", minimum=0, maximum=65535, doc="written to 0x6066 when given"))
    enable_timeout_ms: float = setting(Scalar(
        "float", default=500.0, minimum=1.0,
        doc="time one enable step may take before enable_refused"))
    sdo: tuple[ExtraSdo, ...] = setting(ListOf(
        _EXTRA_SDO_SCHEMA, doc="extra SDO downloads after the standard configuration"),
        bound=False)
    group: str = "drives"
    """Settings key holding the node (``drives`` or ``nodes``), for error paths."""

    @property
    def key(self) -> str:
        """Key path of the node relative to the device (``drives.winch1``)."""
        return f"{self.group}.{self.name}"


DRIVE_SCHEMA = record_schema(DriveSettings, doc="one CANopen node", extra={
    "rpdo": ListOf(_OBJECT_REF, min_items=1, max_items=8,
                   doc="RPDO1 objects (short form of rpdos[0].objects)"),
    "tpdo": ListOf(_OBJECT_REF, min_items=1, max_items=8,
                   doc="TPDO1 objects (short form of tpdos[0].objects)"),
})


@dataclass(frozen=True)
class MasterSettings:
    """Typed settings of the master."""

    interface: str = setting(Scalar(
        "str", default="virtual",
        doc="python-can interface: virtual, socketcan, pcan, kvaser, udp_multicast, ..."))
    channel: str = setting(Scalar("str", default="plc_can0", doc="python-can channel"))
    bitrate: int = setting(Scalar("int", default=1_000_000, minimum=10_000,
                                  maximum=1_000_000))
    sync_period_ms: float = setting(Scalar(
        "float", default=10.0, minimum=0.1,
        doc="SYNC period; equals the owning task's interval"))
    sync_cob_id: int = setting(Scalar("int", default=0x80, minimum=1, maximum=0x7FF))
    boot_timeout_ms: int = setting(Scalar("int", default=2000, minimum=1))
    sdo_timeout_ms: int = setting(Scalar("int", default=300, minimum=1))
    heartbeat_consumer_ms: int = setting(Scalar(
        "int", default=25, minimum=0, doc="a drive silent this long is lost (0 = off)"))
    tpdo_timeout_cycles: int = setting(Scalar(
        "int", default=2, minimum=1, doc="cycles without TPDO before pdo_timeout"))
    nmt_reset: NmtReset = setting(Scalar("str", default="node",
                                         choices=("node", "communication")))
    heartbeat_producer_ms: int = setting(Scalar(
        "int", default=0, minimum=0, maximum=65535,
        doc="the master's own heartbeat period (0 = off)"))
    master_node_id: int = setting(Scalar(
        "int", default=127, minimum=1, maximum=127,
        doc="node id of the master's heartbeat (0x700 + id)"))
    sdo_channels: tuple[str, ...] = setting(ListOf(
        Scalar("str"), max_items=16,
        doc="names of SDO request channels for SdoTransfer blocks (variables "
            "<device>.<channel>.*)"))
    drives: tuple[DriveSettings, ...] = setting(MapOf(
        DRIVE_SCHEMA, doc="node name -> node (profile cia402 by default)"), bound=False)
    """The nodes of both ``drives`` and ``nodes``, in that order."""

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any]) -> MasterSettings:
        """Typed settings with the schema's defaults filled in.

        The settings are resolved against :data:`MASTER_SCHEMA` by the resolver every
        driver uses (:func:`runtime.drivers.settings_resolver.resolve_settings`), so
        that a master built in code is checked like one built from YAML.

        Raises
        ------
        ConfigError
            Naming every key path that is wrong, no node at all, or two nodes on one
            node id.
        """
        return _master_settings(settings)


MASTER_SCHEMA = record_schema(
    MasterSettings, doc="CANopen master: CiA 402 drives and any other nodes",
    extra={"nodes": MapOf(DRIVE_SCHEMA, doc="node name -> node (profile none by default)")})


def _object(raw: Any) -> ObjectMapping:
    if isinstance(raw, Mapping):
        bits = tuple((str(n), int(b)) for n, b in (raw.get("bits") or {}).items())
        return bind(ObjectMapping, raw, bits=bits)
    return ObjectMapping(raw)


def _pdo(raw: Mapping[str, Any], key: str) -> PdoSettings:
    return bind(PdoSettings, raw, objects=tuple(_object(o) for o in raw["objects"]), key=key)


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


def _drive(name: str, raw: Mapping[str, Any], group: str = "drives") -> DriveSettings:
    """One node from its resolved settings (defaults filled in)."""
    profile = Profile.named(str(raw.get("profile")
                                or ("cia402" if group == "drives" else "none")))
    node = f"{group}.{name}"
    return bind(
        DriveSettings, raw, name=name, group=group, profile=profile,
        identity=bind(Identity, raw.get("identity") or {}),
        rpdos=_pdos(raw, "rpdo", "rpdos", profile, DEFAULT_RPDO, node),
        tpdos=_pdos(raw, "tpdo", "tpdos", profile, DEFAULT_TPDO, node),
        sdo=tuple(bind(ExtraSdo, e) for e in raw.get("sdo") or ()))


def _master_settings(settings: Mapping[str, Any]) -> MasterSettings:
    """See :meth:`MasterSettings.from_settings`."""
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
    return bind(MasterSettings, resolved, drives=tuple(drives))
