"""Who may do what: anonymous sessions browse, read and subscribe; users write and command.

A forced variable's value carries ``GoodLocalOverride`` (see :mod:`hmi.opcua.server`).

Writes to the PLC's nodes never touch the address space: they are checked and queued by
``PlcView.write_variable`` (applied at the next cycle boundary) and the new value comes
back with the next snapshot, as for the HMI. The refusals map to OPC UA status codes.
"""

from __future__ import annotations

import contextvars
import logging
from typing import Any

from asyncua import ua
from asyncua.crypto.permission_rules import USER_TYPES, PermissionRuleset, User, UserRole
from asyncua.server.address_space import AddressSpace, AttributeService
from asyncua.server.internal_server import InternalServer
from asyncua.ua.ua_binary import struct_from_binary

from hmi.opcua.address_space import PlcNodes
from hmi.opcua.type_mapping import from_variant
from hmi.opcua.users import UserBook
from hmi.plc_view import PlcView
from runtime.errors import BindingError, OutOfRangeError, PlcError

_log = logging.getLogger(__name__)

_WRITE_REQUEST = ua.NodeId(ua.ObjectIds.WriteRequest_Encoding_DefaultBinary)
_CALL_REQUEST = ua.NodeId(ua.ObjectIds.CallRequest_Encoding_DefaultBinary)
_READ_ONLY = 1 << ua.AccessLevel.CurrentRead.value


class PlcUserManager:
    """Anonymous sessions as read-only users; user names checked against the users file.

    Parameters
    ----------
    users
        The users allowed to write, or ``None``: then no user name is accepted.
    """

    def __init__(self, users: UserBook | None) -> None:
        self._users = users

    def get_user(
        self, iserver: InternalServer, username: str | None = None,
        password: str | None = None, certificate: Any = None,
    ) -> User | None:
        """The session's user; ``None`` refuses the session (BadUserAccessDenied)."""
        # X509 identity tokens are not offered, so no user name means anonymous (the
        # certificate passed here is the secure channel's, not an identity).
        if username is None:
            return User(role=UserRole.Anonymous)
        if self._users is not None and username is not None and self._users.check(
            username, password
        ):
            return User(role=UserRole.User, name=username)
        _log.warning("OPC UA: refused user %r (unknown name or wrong password)", username)
        return None


ANONYMOUS_METHODS = frozenset({
    ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh),
    ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh2),
    ua.NodeId(ua.ObjectIds.Server_GetMonitoredItems),
})
"""Methods that only read, which anonymous alarm viewers need."""


class PlcPermissions(PermissionRuleset):  # type: ignore[misc]
    """Anonymous: every user service, Call of reading methods only; users: every user
    service.

    An anonymous Write passes this check so that each of its WriteValues gets its own
    StatusCode (``BadUserAccessDenied``, from :class:`PlcAttributeService`), as OPC UA
    Part 4 lists them for the Write service: a SCADA's batch write gets one result per
    item instead of a service fault (on which node-opcua's client throws).
    """

    def __init__(self) -> None:
        users = {ua.NodeId(t) for t in USER_TYPES}
        self._allowed = {
            UserRole.User: users,
            UserRole.Anonymous: users - {_CALL_REQUEST},
            UserRole.Admin: users,
        }

    def check_validity(self, user: User, action_type_id: ua.NodeId, body: Any) -> bool:
        """Whether ``user`` may send this request (``body``: its undecoded Buffer).

        For a Call, also records the caller in :data:`CALLER` (asyncua does not hand
        the session's user to a method; this check runs in the task that then calls it).
        """
        if action_type_id == _CALL_REQUEST:
            CALLER.set(user)
        if action_type_id in self._allowed.get(user.role, set()):
            return True
        if user.role is UserRole.Anonymous and action_type_id == _CALL_REQUEST:
            # Decoded from a shadow copy: the server decodes the body itself afterwards.
            params = struct_from_binary(ua.CallParameters, body.copy())
            return all(m.MethodId in ANONYMOUS_METHODS for m in params.MethodsToCall)
        return False


CALLER: contextvars.ContextVar[User | None] = contextvars.ContextVar("opcua_caller",
                                                                   default=None)
"""The user of the Call request being served (set by :class:`PlcPermissions`)."""


def is_authenticated(user: User | None) -> bool:
    """Whether a session's user logged in with a name (may write and command)."""
    return user is not None and user.role is UserRole.User and user.name is not None


class UserAccessLevels:
    """Anonymous sessions read UserAccessLevel without CurrentWrite on the PLC's nodes.

    asyncua keeps one UserAccessLevel per node; this PostRead hook answers for the
    session's user, so a generic client shows writable parameters as read-only to an
    anonymous user (a write would be refused with BadUserAccessDenied anyway).
    """

    def __init__(self, nodes: PlcNodes) -> None:
        self._nodes = nodes
        self._read_only = ua.DataValue(ua.Variant(_READ_ONLY, ua.VariantType.Byte))

    def __call__(self, event: Any, dispatcher: Any) -> None:
        """Patch the results of one Read request in place (asyncua's callback form)."""
        if is_authenticated(event.user) or event.response_params is None:
            return
        for i, item in enumerate(event.request_params.NodesToRead):
            if (item.AttributeId == ua.AttributeIds.UserAccessLevel
                    and item.NodeId in self._nodes.by_nodeid):
                event.response_params[i] = self._read_only


class PlcAttributeService(AttributeService):  # type: ignore[misc]
    """Writes to the PLC's nodes go to ``PlcView.write_variable``; others as asyncua does.

    Parameters
    ----------
    aspace
        The server's address space.
    view
        The PLC.
    nodes
        The PLC's nodes.
    """

    def __init__(self, aspace: AddressSpace, view: PlcView, nodes: PlcNodes) -> None:
        super().__init__(aspace)
        self._view = view
        self._nodes = nodes

    async def write(
        self, params: ua.WriteParameters, user: User = User(role=UserRole.Admin)  # noqa: B008
    ) -> list[ua.StatusCode]:
        """One status per item, in order (the signature is asyncua's); an anonymous
        session's items are each ``BadUserAccessDenied``, whatever node they name."""
        if user.role is UserRole.Anonymous:  # (Admin: the server's own session)
            return [ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
                    for _ in params.NodesToWrite]
        results: list[ua.StatusCode] = []
        for item in params.NodesToWrite:
            if item.NodeId.NamespaceIndex == self._nodes.namespace_index:
                results.append(ua.StatusCode(self._write_plc(item, user)))
            else:
                results.extend(await super().write(ua.WriteParameters([item]), user))
        return results

    def _write_plc(self, item: ua.WriteValue, user: User) -> Any:
        """The ``ua.StatusCodes`` value answering one write."""
        if not is_authenticated(user):
            return ua.StatusCodes.BadUserAccessDenied
        node = self._nodes.by_nodeid.get(item.NodeId)
        if node is None:  # a diagnostic, folder, property or method of ours, or nothing
            known = item.NodeId in self._aspace
            return ua.StatusCodes.BadNotWritable if known else ua.StatusCodes.BadNodeIdUnknown
        if item.AttributeId != ua.AttributeIds.Value or not node.writable:
            return ua.StatusCodes.BadNotWritable
        if item.IndexRange:
            return ua.StatusCodes.BadWriteNotSupported
        variant = item.Value.Value if item.Value is not None else None
        if variant is None:
            return ua.StatusCodes.BadTypeMismatch
        try:
            value = from_variant(variant, node.vtype, node.is_array)
            self._view.write_variable(node.name, value)
        except OutOfRangeError:
            return ua.StatusCodes.BadOutOfRange
        except BindingError:
            return ua.StatusCodes.BadNodeIdUnknown
        except PermissionError:
            return ua.StatusCodes.BadNotWritable
        except (TypeError, ValueError):
            return ua.StatusCodes.BadTypeMismatch
        except PlcError:  # StateError, or a PLC proxy that cannot pass the write on
            return ua.StatusCodes.BadInvalidState
        _log.info("OPC UA: %s wrote %s", user.name, node.name)
        return ua.StatusCodes.Good
