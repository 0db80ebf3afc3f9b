"""The PLC's nodes: process image and parameters under Variables, status under Diagnostics.

Layout (``<project>`` is the project's name, every node in the namespace
``urn:capsule-plc:<project>``)::

    Objects/<project>/                 ns=<i>;s=Plc/, methods Start, Stop, QuickStop, Ack
        Variables/pose/x_mm            ns=<i>;s=pose.x_mm      (one folder per dotted part)
        Diagnostics/PlcState           ns=<i>;s=Diagnostics/PlcState
        Diagnostics/Tasks/<task>/...   cycles, exec and lateness statistics, overruns
        Diagnostics/Devices/<dev>/...  kind, quality, numeric statistics

Variable NodeIds are the variable's name, as TwinCAT's ``ns=4;s=GVL.var``; the other
nodes' string ids contain ``/``, which a variable name never does, so they cannot clash.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from asyncua import Server, ua

from hmi.opcua.type_mapping import engineering_units, to_variant, variant_type

_READ = 1 << ua.AccessLevel.CurrentRead.value
_WRITE = 1 << ua.AccessLevel.CurrentWrite.value
_NUMERIC = frozenset(
    {"SINT", "INT", "DINT", "LINT", "USINT", "UINT", "UDINT", "ULINT", "REAL", "LREAL", "TIME"}
)

@dataclass(frozen=True)
class VariableNode:
    """A process-image variable or block parameter as a UA variable."""

    name: str
    nodeid: ua.NodeId
    vtype: ua.VariantType
    is_array: bool
    writable: bool


@dataclass(frozen=True)
class DiagnosticNode:
    """A status value as a UA variable."""

    nodeid: ua.NodeId
    vtype: ua.VariantType
    path: tuple[str, ...]
    """Keys into ``PlcView.status()`` (see :func:`status_value`)."""


@dataclass
class PlcNodes:
    """The nodes made for one PLC, for the server's updates, writes and methods."""

    namespace_index: int
    plc_object: ua.NodeId
    variables: dict[str, VariableNode] = field(default_factory=dict)
    by_nodeid: dict[ua.NodeId, VariableNode] = field(default_factory=dict)
    diagnostics: list[DiagnosticNode] = field(default_factory=list)


class _Builder:
    """Collects AddNodesItems (added in one call: much faster than node by node)."""

    def __init__(self, idx: int) -> None:
        self.idx = idx
        self.items: list[ua.AddNodesItem] = []
        self.folders: dict[str, ua.NodeId] = {}

    def folder(self, path: str, parent: ua.NodeId, leaf: str | None = None) -> ua.NodeId:
        """The folder of string id ``path``, made under ``parent`` if new.

        Its browse name is ``leaf``, by default the part of ``path`` after the last ``/``.
        """
        if path in self.folders:
            return self.folders[path]
        nodeid = ua.NodeId(path, self.idx)
        leaf = path.rsplit("/", 1)[-1] if leaf is None else leaf
        attrs = ua.ObjectAttributes(DisplayName=ua.LocalizedText(leaf), EventNotifier=0)
        self.items.append(ua.AddNodesItem(
            ParentNodeId=parent, ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes),
            RequestedNewNodeId=nodeid, BrowseName=ua.QualifiedName(leaf, self.idx),
            NodeClass=ua.NodeClass.Object, NodeAttributes=attrs,
            TypeDefinition=ua.NodeId(ua.ObjectIds.FolderType)))
        self.folders[path] = nodeid
        return nodeid

    def variable(
        self, nodeid: ua.NodeId, leaf: str, parent: ua.NodeId, value: ua.Variant,
        *, description: str = "", writable: bool = False, dims: list[int] | None = None,
        analog: bool = False, sampling_ms: float = 0.0,
    ) -> None:
        assert value.VariantType is not None
        attrs = ua.VariableAttributes(
            DisplayName=ua.LocalizedText(leaf), Description=ua.LocalizedText(description),
            Value=value, DataType=ua.NodeId(value.VariantType.value),
            ValueRank=ua.ValueRank.OneDimension if dims else ua.ValueRank.Scalar,
            ArrayDimensions=dims, AccessLevel=_READ | (_WRITE if writable else 0),
            UserAccessLevel=_READ | (_WRITE if writable else 0),
            MinimumSamplingInterval=sampling_ms, Historizing=False, WriteMask=0, UserWriteMask=0)
        typedef = ua.ObjectIds.BaseAnalogType if analog else ua.ObjectIds.BaseDataVariableType
        self.items.append(ua.AddNodesItem(
            ParentNodeId=parent, ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes),
            RequestedNewNodeId=nodeid, BrowseName=ua.QualifiedName(leaf, self.idx),
            NodeClass=ua.NodeClass.Variable, NodeAttributes=attrs,
            TypeDefinition=ua.NodeId(typedef)))

    def prop(self, owner: ua.NodeId, name: str, value: ua.Variant, datatype: int) -> None:
        """A property (``EngineeringUnits``, ``EURange``) of a variable."""
        owner_id = owner.Identifier
        attrs = ua.VariableAttributes(
            DisplayName=ua.LocalizedText(name), Value=value, DataType=ua.NodeId(datatype),
            ValueRank=ua.ValueRank.Scalar, AccessLevel=_READ, UserAccessLevel=_READ,
            WriteMask=0, UserWriteMask=0, Historizing=False)
        self.items.append(ua.AddNodesItem(
            ParentNodeId=owner, ReferenceTypeId=ua.NodeId(ua.ObjectIds.HasProperty),
            RequestedNewNodeId=ua.NodeId(f"{owner_id}/{name}", self.idx),
            BrowseName=ua.QualifiedName(name, 0), NodeClass=ua.NodeClass.Variable,
            NodeAttributes=attrs, TypeDefinition=ua.NodeId(ua.ObjectIds.PropertyType)))


def _initial(iec_type: str, shape: list[int]) -> ua.Variant:
    vtype = variant_type(iec_type)
    zero: Any = "" if vtype is ua.VariantType.String else False if iec_type == "BOOL" else 0
    return to_variant([zero] * shape[0] if shape else zero, vtype, bool(shape))


async def build_nodes(
    server: Server, idx: int, project_name: str, info: dict[str, dict[str, Any]],
    status: dict[str, Any], sampling_ms: float,
) -> PlcNodes:
    """Add the PLC's nodes to ``server`` and return what the server needs to run them.

    Parameters
    ----------
    server
        An initialised asyncua server, not yet started.
    idx
        Index of the PLC's namespace.
    info
        ``PlcView.variable_info()``.
    status
        ``PlcView.status()``: the tasks and devices found here get diagnostics nodes.
    sampling_ms
        Fastest rate at which values change (the update interval, ms).

    Raises
    ------
    ValueError
        A variable of an IEC type with no UA counterpart.
    """
    b = _Builder(idx)
    objects = ua.NodeId(ua.ObjectIds.ObjectsFolder)
    root = b.folder("Plc/", objects, project_name)
    # The object carries the methods and emits the fault events: not a plain folder.
    b.items[-1].TypeDefinition = ua.NodeId(ua.ObjectIds.BaseObjectType)
    nodes = PlcNodes(namespace_index=idx, plc_object=root)
    var_root = b.folder("Variables/", root, "Variables")
    for name in sorted(info):
        meta = info[name]
        parts = name.split(".")
        parent = var_root
        for depth in range(1, len(parts)):
            parent = b.folder(f"Variables/{'/'.join(parts[:depth])}", parent)
        shape = list(meta.get("shape") or [])
        iec = str(meta["type"])
        nodeid = ua.NodeId(name, idx)
        analog = iec in _NUMERIC
        b.variable(nodeid, parts[-1], parent, _initial(iec, shape),
                   description=str(meta.get("description") or ""),
                   writable=bool(meta.get("writable")), dims=shape or None, analog=analog,
                   sampling_ms=sampling_ms)
        if analog and meta.get("unit"):
            eu = engineering_units(str(meta["unit"]))
            b.prop(nodeid, "EngineeringUnits", ua.Variant(eu), ua.ObjectIds.EUInformation)
        lo, hi = meta.get("min"), meta.get("max")
        if analog and lo is not None and hi is not None:
            b.prop(nodeid, "EURange", ua.Variant(ua.Range(float(lo), float(hi))),
                   ua.ObjectIds.Range)
        node = VariableNode(name, nodeid, variant_type(iec), bool(shape),
                            bool(meta.get("writable")))
        nodes.variables[name] = node
        nodes.by_nodeid[nodeid] = node
    _diagnostics(b, nodes, root, status, sampling_ms)
    results = await server.iserver.isession.add_nodes(b.items)
    for item, result in zip(b.items, results, strict=True):
        if not result.StatusCode.is_good():
            raise ValueError(f"cannot add node {item.RequestedNewNodeId.to_string()}: "
                             f"{result.StatusCode.name}")
    return nodes


_STAT_KEYS = ("last", "mean", "p50", "p99", "max")
ACTIVE_FAULTS = "#active"
"""Path element: the number of faults not yet acknowledged in ``status["faults"]``."""


def status_value(status: dict[str, Any], path: tuple[str, ...]) -> Any:
    """The value at ``path`` in ``PlcView.status()``.

    Raises
    ------
    KeyError, TypeError
        Nothing at that path (a device or statistic that is gone).
    """
    value: Any = status
    for key in path:
        if key == ACTIVE_FAULTS:
            return sum(1 for f in value if not f["acknowledged"])
        value = value[key]
    return value


def _diagnostics(
    b: _Builder, nodes: PlcNodes, root: ua.NodeId, status: dict[str, Any], sampling_ms: float,
) -> None:
    diag = b.folder("Diagnostics/", root, "Diagnostics")
    d = ua.VariantType

    def add(name: str, vtype: ua.VariantType, path: tuple[str, ...], parent: ua.NodeId,
            doc: str) -> None:
        nodeid = ua.NodeId(f"{parent.Identifier.rstrip('/')}/{name}", b.idx)
        zero: Any = "" if vtype is d.String else 0.0 if vtype is d.Double else 0
        b.variable(nodeid, name, parent, ua.Variant(zero, vtype), description=doc,
                   sampling_ms=sampling_ms)
        nodes.diagnostics.append(DiagnosticNode(nodeid, vtype, path))

    add("PlcState", d.String, ("plc_state",), diag, "RUN, STOP or ERROR")
    add("TimeS", d.Double, ("time_s",), diag, "PLC clock (s)")
    add("Cycles", d.UInt64, ("cycles",), diag, "cycles of the first task")
    add("ActiveFaults", d.UInt32, ("faults", ACTIVE_FAULTS), diag,
        "faults not yet acknowledged")
    add("ForcedCount", d.UInt32, ("forces", "count"), diag,
        "variables forced now (their values: GoodLocalOverride)")
    tasks = b.folder("Diagnostics/Tasks", diag)
    for tname in status.get("tasks", {}):
        tfolder = b.folder(f"Diagnostics/Tasks/{tname}", tasks)
        add("IntervalMs", d.Double, ("tasks", tname, "interval_ms"), tfolder, "period (ms)")
        for key, doc in (("cycles", "cycles run"), ("overruns", "watchdog overruns"),
                         ("watchdog_trips", "watchdog reactions")):
            add(_camel(key), d.UInt64, ("tasks", tname, key), tfolder, doc)
        for group in ("exec_ms", "lateness_ms"):
            what = group.removesuffix("_ms")
            for stat in _STAT_KEYS:
                add(f"{_camel(what)}{stat.capitalize()}Ms", d.Double,
                    ("tasks", tname, group, stat), tfolder, f"{what} time, {stat} (ms)")
    devices = b.folder("Diagnostics/Devices", diag)
    for dname, dev in status.get("devices", {}).items():
        dfolder = b.folder(f"Diagnostics/Devices/{dname}", devices)
        add("Kind", d.String, ("devices", dname, "kind"), dfolder, "driver kind")
        add("Quality", d.String, ("devices", dname, "quality"), dfolder, "GOOD, STALE or BAD")
        for key, value in dev.get("stats", {}).items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                add(_camel(key), d.Double, ("devices", dname, "stats", key), dfolder, key)


def _camel(key: str) -> str:
    return "".join(part.capitalize() for part in key.split("_"))
