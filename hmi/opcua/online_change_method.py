"""The OPC UA method of online change: ``OnlineChange(Config, DryRun) -> (Outcome, Record)``.

On ``Objects/<project>`` beside ``Force`` (NodeId ``ns=1;s=Plc/OnlineChange``), for
users of the users file only (anonymous Calls are refused by
:class:`~hmi.opcua.access.PlcPermissions`). ``Config`` is the project file (empty: the
running one), ``DryRun`` only shows the change set. The PLC's answer comes back as
``Outcome`` (``applied``, ``dry_run``, ``unchanged``, ``refused``, ``invalid``,
``failed``) and ``Record`` (the change record as JSON: errors, change set, state
transfers, switch), with Good; a file outside the project's folder is
BadInvalidArgument, another change in progress BadInvalidState. Audited as ``opcua
USER``. The change takes seconds: it runs off the server's event loop.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import Awaitable, Callable
from typing import Any

from asyncua import Node, Server, ua

from hmi.opcua.access import CALLER, is_authenticated
from hmi.opcua.address_space import PlcNodes
from hmi.plc_view import OnlineChangeControl
from runtime.errors import PlcError

_log = logging.getLogger(__name__)


async def add_online_change_method(server: Server, nodes: PlcNodes,
                                   plc: OnlineChangeControl) -> None:
    """Add ``OnlineChange`` to the PLC's object."""
    node = Node(server.iserver.isession, nodes.plc_object)
    idx = nodes.namespace_index
    text, flag = ua.VariantType.String, ua.VariantType.Boolean
    await node.add_method(ua.NodeId("Plc/OnlineChange", idx),
                          ua.QualifiedName("OnlineChange", idx), _online_change(plc),
                          [text, flag], [text, text])


def _online_change(plc: OnlineChangeControl) -> Callable[..., Awaitable[Any]]:
    async def call(parent: ua.NodeId, config: Any = None, dry_run: Any = None
                   ) -> ua.StatusCode | list[ua.Variant]:
        user = CALLER.get()
        if user is None or not is_authenticated(user):
            return ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
        by = f"opcua {user.name}"
        config = config.Value if isinstance(config, ua.Variant) else config
        dry_run = dry_run.Value if isinstance(dry_run, ua.Variant) else dry_run
        if not isinstance(config, str) or not isinstance(dry_run, bool):
            return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
        loop = asyncio.get_running_loop()
        try:
            record = await loop.run_in_executor(None, plc.online_change, config or None,
                                                dry_run, by)
        except ValueError as err:
            _log.info("OPC UA: online change refused: %s", err)
            return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
        except PlcError as err:  # another change in progress; a proxy that cannot pass it
            _log.info("OPC UA: online change refused: %s", err)
            return ua.StatusCode(ua.StatusCodes.BadInvalidState)
        return [ua.Variant(str(record.get("outcome")), ua.VariantType.String),
                ua.Variant(json.dumps(record, default=str), ua.VariantType.String)]

    return call
