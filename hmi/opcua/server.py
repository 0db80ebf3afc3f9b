"""The OPC UA server: asyncua on its own event loop in a background thread.

Like the HMI it only reads the PLC's snapshots and status and queues commands and
writes through :class:`~hmi.plc_view.PlcView`; it never runs on, nor waits for, the
cycle thread. Values are copied from the snapshots every ``update_interval_s``;
subscriptions see them at their own rate, never faster than that. A forced variable's
value goes out with the StatusCode ``GoodLocalOverride`` (from the status's forced
names, every ``diagnostics_interval_s``); ``Diagnostics/ForcedCount`` counts them.

Example
-------
>>> server = OpcUaServer(plc, OpcUaSettings("capsule", port=0))   # doctest: +SKIP
>>> server.start()                                                # returns once listening
>>> print(server.url)                                             # opc.tcp://127.0.0.1:...
>>> server.stop()
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from datetime import UTC, datetime
from typing import Any

from asyncua import Node, Server, ua
from asyncua.common.callback import CallbackType

from hmi.loop_thread import LoopThreadServer
from hmi.opcua.access import (
    PlcAttributeService,
    PlcPermissions,
    PlcUserManager,
    UserAccessLevels,
)
from hmi.opcua.address_space import PlcNodes, build_nodes, status_value
from hmi.opcua.alarms import FaultAlarms
from hmi.opcua.certificate import ensure_certificate
from hmi.opcua.force_methods import add_force_methods
from hmi.opcua.online_change_method import add_online_change_method
from hmi.opcua.settings import OpcUaSettings, SecurityMode
from hmi.opcua.type_mapping import QUALITY_TO_STATUS, to_variant
from hmi.opcua.users import UserBook
from hmi.plc_view import ForceControl, OnlineChangeControl, PlcCommand, PlcView
from runtime.errors import PlcError

_log = logging.getLogger(__name__)

START_TIMEOUT_S = 60.0
"""Longest wait for the server to build its address space and listen (s): asyncua's
standard address space alone takes 2 s on a quiet 2-core VM and over 20 s on a loaded
one (a small board is slower still)."""

METHODS: dict[str, PlcCommand] = {
    "Start": PlcCommand.START,
    "Stop": PlcCommand.STOP,
    "QuickStop": PlcCommand.QUICK_STOP,
    "Ack": PlcCommand.ACK,
}
"""UA method name -> the PLC command it queues."""

FAULT_SEVERITY: dict[str, int] = {"ERROR": 800, "WARNING": 500, "INFO": 200}
"""UA event severity (1..1000) of the PLC's fault severities."""

_FORCED = ua.StatusCode(ua.StatusCodes.GoodLocalOverride)
"""Status of a forced variable's value (Part 4: "the value has been overridden")."""

_BAD_TYPE = ua.StatusCode(ua.StatusCodes.BadTypeMismatch)
"""Status of a snapshot value that does not fit its declared type or shape."""

FAULT_EVENT_TYPE = "PlcFaultEventType"
"""Browse name of the event type of PLC faults (a BaseEventType with fault fields)."""


class OpcUaServer(LoopThreadServer):
    """OPC UA server of one PLC.

    Parameters
    ----------
    view
        The PLC to show and command (the real PLC or a communication process's proxy).
    settings
        Address, project name, users file and update rates.

    Raises
    ------
    runtime.errors.ConfigError
        The users file is unreadable or holds something other than hashes.
    """

    def __init__(self, view: PlcView, settings: OpcUaSettings) -> None:
        self._view = view
        self.settings = settings
        self._users = UserBook.load(settings.users_file) if settings.users_file else None
        super().__init__("the OPC UA server", "opcua-server", START_TIMEOUT_S)
        self._server: Server | None = None
        self._nodes: PlcNodes | None = None
        self._updater: asyncio.Task[None] | None = None
        self._fault_event: Any = None
        self._alarms = FaultAlarms(view)
        self._published: dict[ua.NodeId, tuple[Any, ...]] = {}
        self._seen_faults: set[tuple[Any, ...]] = set()
        self._forced: frozenset[str] = frozenset()
        """The names forced at the last status (their values go out GoodLocalOverride)."""
        self.updates = 0
        """Snapshots copied into the address space so far (for tests and benchmarks)."""

    @property
    def port(self) -> int:
        """The port listened on (the one picked when configured with port 0)."""
        if self._port is None:
            raise PlcError("the OPC UA server is not running: call start() first")
        return self._port

    @property
    def url(self) -> str:
        """Endpoint address, e.g. ``opc.tcp://127.0.0.1:4840/``."""
        host = self.settings.host
        host = f"[{host}]" if ":" in host else host
        return f"opc.tcp://{host}:{self.port}/"

    def describe(self) -> dict[str, Any]:
        """``{"url", "port", "namespace"}`` (what a communication process reports)."""
        return {"url": self.url, "port": self.port, "namespace": self.settings.namespace_uri}

    @property
    def namespace_index(self) -> int:
        """Index of ``urn:capsule-plc:<project>`` in the server's namespace array."""
        if self._nodes is None:
            raise PlcError("the OPC UA server is not running: call start() first")
        return self._nodes.namespace_index

    def start(self) -> None:
        """Build the address space, listen, and start copying snapshots; return once up.

        Raises
        ------
        runtime.errors.PlcError
            Already started, or the address cannot be bound (in use, not local, ...).
        """
        super().start()
        _log.info("OPC UA server listening on %s", self.url)

    def _cannot_start(self, error: BaseException) -> str:
        return (f"the OPC UA server cannot start on {self.settings.host}:"
                f"{self.settings.port}: {error}")

    async def _startup(self) -> None:
        s = self.settings
        server = Server(user_manager=PlcUserManager(self._users))
        self._server = server
        # ConditionRefresh, for clients that connect while alarms are active.
        server.iserver.bind_condition_methods = True
        await server.init()
        host = f"[{s.host}]" if ":" in s.host else s.host
        server.set_endpoint(f"opc.tcp://{host}:{s.port}/")
        server.set_server_name(f"capsule-plc {s.project_name}")
        await server.set_application_uri(s.namespace_uri)
        server.set_security_policy(await self._security(server),
                                   permission_ruleset=PlcPermissions())
        tokens: list[type] = [ua.AnonymousIdentityToken]
        if self._users is not None:
            tokens.append(ua.UserNameIdentityToken)
        server.set_identity_tokens(tokens)
        idx = await server.register_namespace(s.namespace_uri)
        status = self._view.status()
        nodes = await build_nodes(server, idx, s.project_name, self._view.variable_info(),
                                  status, s.snapshot_interval_s * 1e3)
        self._nodes = nodes
        iserver = server.iserver
        iserver.attribute_service = PlcAttributeService(iserver.aspace, self._view, nodes)
        server.subscribe_server_callback(CallbackType.PostRead, UserAccessLevels(nodes))
        await self._add_methods(server, nodes)
        if isinstance(self._view, ForceControl):
            await add_force_methods(server, nodes, self._view)
        if isinstance(self._view, OnlineChangeControl):
            await add_online_change_method(server, nodes, self._view)
        await self._add_fault_events(server, nodes)
        await self._alarms.setup(server, nodes)
        # Faults raised before the server started are history, not news.
        self._seen_faults = {_fault_key(f) for f in status.get("faults", [])}
        self._forced = _forced_names(status)
        await self._copy_snapshot()
        await self._copy_status(status)
        await server.start()
        self._port = int(server.bserver.port) if server.bserver is not None else s.port
        self._updater = asyncio.create_task(self._update_loop())

    async def _security(self, server: Server) -> list[Any]:
        """The endpoints' policies; loads (or first makes) the certificate when secured."""
        mode = self.settings.security
        secured = [ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
                   ua.SecurityPolicyType.Basic256Sha256_Sign]
        if mode is SecurityMode.NONE:
            return [ua.SecurityPolicyType.NoSecurity]
        cert, key = await ensure_certificate(self.settings.pki_dir, self.settings.namespace_uri)
        await server.load_certificate(str(cert))
        await server.load_private_key(str(key))
        if mode is SecurityMode.BASIC256SHA256_ONLY:
            return secured
        return [ua.SecurityPolicyType.NoSecurity, *secured]

    async def _shutdown(self) -> None:
        updater, self._updater = self._updater, None
        if updater is not None:
            updater.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await updater
        server, self._server = self._server, None
        if server is not None:
            with contextlib.suppress(Exception):  # never started: nothing to close
                await server.stop()

    async def _add_methods(self, server: Server, nodes: PlcNodes) -> None:
        plc = Node(server.iserver.isession, nodes.plc_object)
        for name, command in METHODS.items():
            await plc.add_method(ua.NodeId(f"Plc/{name}", nodes.namespace_index),
                                 ua.QualifiedName(name, nodes.namespace_index),
                                 self._method(command), [], [])

    def _method(self, command: PlcCommand) -> Any:
        async def call(parent: ua.NodeId) -> ua.StatusCode | list[ua.Variant]:
            try:
                self._view.command(command.value)
            except PlcError as err:  # StateError, or a PLC proxy that cannot pass it on
                _log.info("OPC UA: %s refused: %s", command.value, err)
                return ua.StatusCode(ua.StatusCodes.BadInvalidState)
            except ValueError as err:
                _log.info("OPC UA: %s refused: %s", command.value, err)
                return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
            return []

        return call

    async def _add_fault_events(self, server: Server, nodes: PlcNodes) -> None:
        idx = nodes.namespace_index
        etype = await server.create_custom_event_type(
            idx, FAULT_EVENT_TYPE, ua.ObjectIds.BaseEventType,
            [("FaultSource", ua.VariantType.String), ("FaultCode", ua.VariantType.String),
             ("Cycle", ua.VariantType.Int64), ("PlcTimeS", ua.VariantType.Double)])
        # Emitted by the Server object, where generic clients subscribe to events.
        generator = await server.get_event_generator(etype, ua.ObjectIds.Server)
        generator.event.SourceNode = nodes.plc_object
        self._fault_event = generator

    # -- copying snapshots and status ------------------------------------------------

    async def _update_loop(self) -> None:
        s = self.settings
        next_status = time.monotonic() + s.diagnostics_interval_s
        last_cycle: int | None = None
        last_error = ""
        while True:
            t0 = time.monotonic()
            try:
                cycle = self._view.snapshot()[1]
                if cycle != last_cycle:
                    await self._copy_snapshot()
                    last_cycle = cycle
                if t0 >= next_status:
                    next_status = t0 + s.diagnostics_interval_s
                    await self._copy_status(self._view.status())
                last_error = ""
            except Exception as err:  # a PLC proxy may fail for a while; keep serving
                if str(err) != last_error:  # once per kind of trouble, not per poll
                    _log.exception("OPC UA: cannot read the PLC")
                last_error = str(err)
            await asyncio.sleep(max(0.0, s.update_interval_s - (time.monotonic() - t0)))

    async def _copy_snapshot(self) -> None:
        """Copy the values that changed (value or quality) since the last snapshot."""
        assert self._server is not None and self._nodes is not None
        time_s, _, values = self._view.snapshot()
        now = time.time()
        server_ts = datetime.fromtimestamp(now, UTC)
        write = self._server.iserver.aspace.write_attribute_value
        published = self._published
        # The snapshot's own forced names (a PLC's), else the last status's.
        marks = getattr(values, "forced", None)
        forced_names = self._forced if marks is None else frozenset(marks)
        for name, (value, quality, stamp) in values.items():
            node = self._nodes.variables.get(name)
            if node is None:
                continue
            forced = name in forced_names
            key = (value, quality, forced)
            if published.get(node.nodeid) == key:
                continue
            published[node.nodeid] = key
            # The snapshot carries PLC time; the wall clock of this copy minus the value's
            # age on the PLC clock is its source time (exact on the real clock).
            source_ts = datetime.fromtimestamp(now - max(0.0, time_s - stamp), UTC)
            try:
                variant = to_variant(value, node.vtype, node.is_array)
                status = _FORCED if forced else QUALITY_TO_STATUS[quality]
            except (TypeError, ValueError, IndexError):  # not what variable_info declared
                variant, status = ua.Variant(), _BAD_TYPE
            dv = ua.DataValue(variant, StatusCode=status, SourceTimestamp=source_ts,
                              ServerTimestamp=server_ts)
            await write(node.nodeid, ua.AttributeIds.Value, dv)
        self.updates += 1

    async def _copy_status(self, status: dict[str, Any]) -> None:
        assert self._server is not None and self._nodes is not None
        now = datetime.now(UTC)
        self._forced = _forced_names(status)
        write = self._server.iserver.aspace.write_attribute_value
        for diag in self._nodes.diagnostics:
            try:
                raw = status_value(status, diag.path)
            except (KeyError, TypeError, IndexError):
                continue  # a device or statistic that is gone: keep the last value
            variant = to_variant(raw, diag.vtype, False)
            key = (variant.Value, 0)
            if self._published.get(diag.nodeid) == key:
                continue
            self._published[diag.nodeid] = key
            await write(diag.nodeid, ua.AttributeIds.Value,
                        ua.DataValue(variant, SourceTimestamp=now, ServerTimestamp=now))
        await self._emit_new_faults(status.get("faults", []))
        await self._alarms.follow(status.get("faults", []))

    async def _emit_new_faults(self, faults: list[dict[str, Any]]) -> None:
        generator = self._fault_event
        if generator is None:
            return
        for fault in faults:
            key = _fault_key(fault)
            if key in self._seen_faults:
                continue
            self._seen_faults.add(key)
            event = generator.event
            event.FaultSource = str(fault.get("source", ""))
            event.FaultCode = str(fault.get("code", ""))
            event.Cycle = int(fault.get("cycle", 0))
            event.PlcTimeS = float(fault.get("time_s", 0.0))
            event.SourceName = event.FaultSource
            event.Severity = FAULT_SEVERITY.get(str(fault.get("severity")), 500)
            await generator.trigger(
                message=f"{event.FaultSource} {event.FaultCode}: {fault.get('message', '')}")


def _forced_names(status: dict[str, Any]) -> frozenset[str]:
    """The forced variables a status names (none for a PLC without forcing)."""
    forces = status.get("forces")
    names = forces.get("names", []) if isinstance(forces, dict) else []
    return frozenset(str(n) for n in names)


def _fault_key(fault: dict[str, Any]) -> tuple[Any, ...]:
    return (fault.get("source"), fault.get("code"), fault.get("time_s"), fault.get("cycle"),
            fault.get("message"))


def make_opcua_server(view: PlcView, settings: OpcUaSettings) -> OpcUaServer:
    """The OPC UA server of ``view``, not started (for the process that hosts servers)."""
    return OpcUaServer(view, settings)
