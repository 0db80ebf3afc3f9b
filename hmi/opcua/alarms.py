"""PLC faults as OPC UA Alarms & Conditions: one AlarmCondition per fault source and code.

A condition becomes active and unacknowledged when a fault of ERROR severity appears
and is retained (``ConditionRefresh`` sends it again to a client that connects later).
``Acknowledge`` on a condition queues the PLC's ``ack`` command, which acknowledges
every fault, as the HMI's button does; the conditions follow the PLC's fault list, so
an acknowledge from the HMI or another client clears them too.
"""

from __future__ import annotations

import copy
import logging
import uuid
from datetime import UTC, datetime
from typing import Any

from asyncua import Server, ua

from hmi.opcua.address_space import PlcNodes
from hmi.plc_view import PlcCommand, PlcView
from runtime.errors import PlcError

_log = logging.getLogger(__name__)

ALARM_SEVERITY = 800
"""UA severity of the conditions (ERROR faults only raise one)."""


class FaultAlarms:
    """The conditions of one PLC's faults.

    Parameters
    ----------
    view
        The PLC (for the ``ack`` command).
    """

    def __init__(self, view: PlcView) -> None:
        self._view = view
        self._server: Server | None = None
        self._nodes: PlcNodes | None = None
        self._template: Any = None
        self._active: dict[tuple[str, str], ua.NodeId] = {}
        self._known: dict[ua.NodeId, tuple[str, str]] = {}

    async def setup(self, server: Server, nodes: PlcNodes) -> None:
        """Make the event template and serve ``Acknowledge``; before the server starts."""
        self._server, self._nodes = server, nodes
        generator = await server.get_event_generator(ua.ObjectIds.AlarmConditionType,
                                                     ua.ObjectIds.Server)
        self._template = generator.event
        server.link_method(server.get_node(ua.ObjectIds.AcknowledgeableConditionType_Acknowledge),
                           self._acknowledge)

    async def follow(self, faults: list[dict[str, Any]]) -> None:
        """Raise conditions for unacknowledged ERROR faults; clear those acknowledged."""
        pending: dict[tuple[str, str], dict[str, Any]] = {}
        for fault in faults:
            if fault.get("severity") == "ERROR" and not fault.get("acknowledged"):
                pending[(str(fault.get("source")), str(fault.get("code")))] = fault
        for key, fault in pending.items():
            if key not in self._active:
                self._active[key] = await self._condition_node(key)
                await self._emit(key, fault, active=True)
        for key in [k for k in self._active if k not in pending]:
            await self._emit(key, None, active=False)
            del self._active[key]

    async def _condition_node(self, key: tuple[str, str]) -> ua.NodeId:
        """The object node of a condition (made on first use; the ConditionId)."""
        assert self._server is not None and self._nodes is not None
        nodeid = ua.NodeId(f"Alarms/{key[0]}/{key[1]}", self._nodes.namespace_index)
        if nodeid not in self._known:
            attrs = ua.ObjectAttributes(DisplayName=ua.LocalizedText(f"{key[0]} {key[1]}"),
                                        EventNotifier=0)
            item = ua.AddNodesItem(
                ParentNodeId=self._nodes.plc_object,
                ReferenceTypeId=ua.NodeId(ua.ObjectIds.HasComponent),
                RequestedNewNodeId=nodeid,
                BrowseName=ua.QualifiedName(f"{key[0]}.{key[1]}", self._nodes.namespace_index),
                NodeClass=ua.NodeClass.Object, NodeAttributes=attrs,
                TypeDefinition=ua.NodeId(ua.ObjectIds.BaseObjectType))
            (result,) = await self._server.iserver.isession.add_nodes([item])
            result.StatusCode.check()
            self._known[nodeid] = key
        return nodeid

    async def _emit(self, key: tuple[str, str], fault: dict[str, Any] | None,
                    active: bool) -> None:
        assert self._server is not None and self._nodes is not None
        event = copy.copy(self._template)
        now = datetime.now(UTC)
        event.EventId = ua.Variant(uuid.uuid4().bytes, ua.VariantType.ByteString)
        event.Time = event.ReceiveTime = now
        event.NodeId = self._active[key]
        event.SourceNode = self._nodes.plc_object
        event.SourceName = key[0]
        event.ConditionName = f"{key[0]} {key[1]}"
        event.Severity = ALARM_SEVERITY
        text = str(fault.get("message", "")) if fault else "acknowledged"
        event.Message = ua.LocalizedText(f"{key[0]} {key[1]}: {text}")
        event.Retain = active
        for state, on, yes, no in (("EnabledState", True, "Enabled", "Disabled"),
                                   ("ActiveState", active, "Active", "Inactive"),
                                   ("AckedState", not active, "Acknowledged", "Unacknowledged")):
            setattr(event, state, ua.LocalizedText(yes if on else no))
            setattr(event, f"{state}/Id", on)
            # TransitionTime stays unset: asyncua (2.1) cannot encode the UtcTime-typed
            # fields of its condition event objects.
        await self._server.iserver.isession.subscription_service.trigger_event(event)

    async def _acknowledge(self, parent: ua.NodeId, *args: Any) -> ua.StatusCode | list[Any]:
        """``Acknowledge(EventId, Comment)`` called on a condition (asyncua's form)."""
        key = self._known.get(parent)
        if key is None:
            return ua.StatusCode(ua.StatusCodes.BadNodeIdUnknown)
        if key not in self._active:
            return ua.StatusCode(ua.StatusCodes.BadConditionBranchAlreadyAcked)
        try:
            self._view.command(PlcCommand.ACK.value)
        except (ValueError, PlcError) as err:
            _log.warning("OPC UA: acknowledge refused: %s", err)
            return ua.StatusCode(ua.StatusCodes.BadInvalidState)
        return []
