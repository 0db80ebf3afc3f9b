"""The OPC UA methods of forcing: ``Force``, ``Release`` and ``ReleaseAll``.

On ``Objects/<project>`` beside ``Start`` and ``Stop``, for users of the users file
only (anonymous Calls of them are refused by :class:`~hmi.opcua.access.PlcPermissions`).
Each goes to the PLC's force table (:class:`~hmi.plc_view.ForceControl`), which checks
it like a write and audits it as ``opcua USER``. Refusals answer the call with a
StatusCode: unknown variable BadInvalidArgument, wrong type BadTypeMismatch, outside
the limits BadOutOfRange, a drive's command without ``force: allowed``
BadUserAccessDenied, a release of a variable not forced BadInvalidState.
"""

from __future__ import annotations

import logging
from collections.abc import Awaitable, Callable
from typing import Any

from asyncua import Node, Server, ua

from hmi.opcua.access import CALLER, is_authenticated
from hmi.opcua.address_space import PlcNodes
from hmi.plc_view import ForceControl
from runtime.errors import BindingError, OutOfRangeError, PlcError

_log = logging.getLogger(__name__)

async def add_force_methods(server: Server, nodes: PlcNodes, forces: ForceControl) -> None:
    """Add the three methods to the PLC's object."""
    plc = Node(server.iserver.isession, nodes.plc_object)
    idx = nodes.namespace_index
    text, anything = ua.VariantType.String, ua.VariantType.Variant
    methods: list[tuple[str, Callable[..., Awaitable[Any]], list[Any], list[Any]]] = [
        ("Force", _force(forces), [text, anything], []),
        ("Release", _release(forces), [text], []),
        ("ReleaseAll", _release_all(forces), [], [text]),
    ]
    for name, func, inputs, outputs in methods:
        await plc.add_method(ua.NodeId(f"Plc/{name}", idx), ua.QualifiedName(name, idx),
                             func, inputs, outputs)


def _caller() -> str | None:
    """``opcua USER`` of the Call being served, None when it is not a user's."""
    user = CALLER.get()
    return f"opcua {user.name}" if user is not None and is_authenticated(user) else None


def _plain(arg: Any) -> Any:
    return arg.Value if isinstance(arg, ua.Variant) else arg


def _refusal(what: str, err: Exception) -> ua.StatusCode:
    """The StatusCode of a refused force or release (logged)."""
    _log.info("OPC UA: %s refused: %s", what, err)
    if isinstance(err, BindingError):
        code = ua.StatusCodes.BadInvalidArgument
    elif isinstance(err, PermissionError):
        code = ua.StatusCodes.BadUserAccessDenied
    elif isinstance(err, OutOfRangeError):
        code = ua.StatusCodes.BadOutOfRange
    elif isinstance(err, (ValueError, TypeError, OverflowError)):
        code = ua.StatusCodes.BadTypeMismatch
    else:  # KeyError: not forced; PlcError: a proxy that cannot pass it on
        code = ua.StatusCodes.BadInvalidState
    return ua.StatusCode(code)


def _force(forces: ForceControl) -> Callable[..., Awaitable[Any]]:
    async def call(parent: ua.NodeId, name: Any = None, value: Any = None
                   ) -> ua.StatusCode | list[ua.Variant]:
        by = _caller()
        if by is None:
            return ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
        name, value = _plain(name), _plain(value)
        if not isinstance(name, str) or value is None:
            return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
        try:
            forces.force(name, value, by)
        except (PlcError, ValueError, TypeError, OverflowError, PermissionError) as err:
            return _refusal(f"force {name}", err)
        return []

    return call


def _release(forces: ForceControl) -> Callable[..., Awaitable[Any]]:
    async def call(parent: ua.NodeId, name: Any = None) -> ua.StatusCode | list[ua.Variant]:
        by = _caller()
        if by is None:
            return ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
        name = _plain(name)
        if not isinstance(name, str):
            return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
        try:
            forces.release_force(name, by)
        except (PlcError, KeyError) as err:
            return _refusal(f"release {name}", err)
        return []

    return call


def _release_all(forces: ForceControl) -> Callable[..., Awaitable[Any]]:
    async def call(parent: ua.NodeId) -> ua.StatusCode | list[ua.Variant]:
        by = _caller()
        if by is None:
            return ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
        try:
            names = forces.release_all_forces(by)
        except PlcError as err:
            return _refusal("release all", err)
        return [ua.Variant(list(names), ua.VariantType.String)]

    return call
