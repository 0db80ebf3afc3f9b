"""Messages between the PLC process and a communication process.

Requests go from the communication process (which faces the network) to the PLC as
JSON, so that nothing a possibly compromised server sends is ever unpickled.
Answers go back pickled: they come from the trusted PLC process.

Request (JSON object)::

    {"id": int, "op": "status" | "variable_info" | "command" | "write" | "forces"
                      | "force" | "release" | "release_all" | "online_change",
     "name": str (command, write, force, release), "value": any JSON (write),
     "value": {"value": any JSON, "by": str} (force), {"by": str} (release, release_all),
     "value": {"config": str | null, "dry_run": bool, "by": str} (online_change),
     "value": {"ticket": int} (online_change_result)}

Answer (pickled tuple; ``id`` is the request's, so a late answer is recognised)::

    (id, True, result)                   # result: dict for status/variable_info, else None
    (id, False, exception class name, message)

The exception classes the PLC raises on purpose travel by name and are raised again on
the other side, so an HTTP API answers 400/403/404/409 exactly as in-process.
"""

from __future__ import annotations

import json
import pickle
from enum import Enum
from typing import Any

from runtime.errors import BindingError, OutOfRangeError, PlcError, StateError


class Op(Enum):
    """What a communication process asks of the PLC."""

    STATUS = "status"
    VARIABLE_INFO = "variable_info"
    COMMAND = "command"
    WRITE = "write"
    FORCES = "forces"
    """The active forces."""
    FORCE = "force"
    RELEASE = "release"
    RELEASE_ALL = "release_all"
    ONLINE_CHANGE = "online_change"
    """Start loading a changed project and switching to it
    (``hmi.plc_view.OnlineChangeControl``); the answer is a ticket."""
    ONLINE_CHANGE_RESULT = "online_change_result"
    """The outcome of a ticket: ``{"done": false}`` while it runs, else the record."""


FORCE_OPS = frozenset({Op.FORCES, Op.FORCE, Op.RELEASE, Op.RELEASE_ALL})
"""The requests of the force table (:class:`hmi.plc_view.ForceControl`)."""
NAMED_OPS = frozenset({Op.COMMAND, Op.WRITE, Op.FORCE, Op.RELEASE})
"""The requests that need a string ``name``."""
MAX_BY_CHARS = 200
"""Longest "who" of a force request."""
MAX_PATH_CHARS = 4096
"""Longest project file name of an online_change request."""


MAX_REQUEST_BYTES = 1024 * 1024
"""A request longer than this is refused unread (the HMI's own body cap is 64 KiB)."""

ERRORS: dict[str, type[Exception]] = {
    cls.__name__: cls
    for cls in (BindingError, StateError, OutOfRangeError, PlcError, PermissionError,
                ValueError, TypeError,
                KeyError)
}
"""Exceptions that keep their class across the process boundary; others become PlcError."""


class ProtocolError(PlcError):
    """A request or answer that does not follow this protocol."""


def encode_request(request_id: int, op: Op, name: str | None = None, value: Any = None
                   ) -> bytes:
    """JSON bytes of one request.

    Raises
    ------
    ValueError
        ``value`` holds NaN or an infinity, or is not JSON-encodable (TypeError).
    """
    body: dict[str, Any] = {"id": request_id, "op": op.value}
    if name is not None:
        body["name"] = name
    if op in (Op.WRITE, Op.FORCE, Op.RELEASE, Op.RELEASE_ALL, Op.ONLINE_CHANGE,
              Op.ONLINE_CHANGE_RESULT):
        body["value"] = value
    return json.dumps(body, separators=(",", ":"), allow_nan=False).encode()


def decode_request(raw: bytes) -> tuple[int, Op, str | None, Any]:
    """``(id, op, name, value)`` of a request.

    Raises
    ------
    ProtocolError
        Not a JSON object with a known ``op`` and, where needed, a string ``name``.
    """

    def refuse(constant: str) -> Any:
        raise ValueError(f"{constant} is not a valid JSON number")

    try:
        body = json.loads(raw, parse_constant=refuse)
    except ValueError as err:
        raise ProtocolError(f"request is not JSON: {err}") from err
    if not isinstance(body, dict):
        raise ProtocolError("request is not a JSON object")
    try:
        op = Op(body.get("op"))
    except ValueError:
        raise ProtocolError(f"unknown request {body.get('op')!r}") from None
    request_id = body.get("id")
    if not isinstance(request_id, int) or isinstance(request_id, bool):
        raise ProtocolError("request without an integer 'id'")
    name = body.get("name")
    if op in NAMED_OPS and not isinstance(name, str):
        raise ProtocolError(f"{op.value} needs a string 'name'")
    value = body.get("value")
    if op is Op.ONLINE_CHANGE:
        _check_online_change(value)
    if op is Op.ONLINE_CHANGE_RESULT and not (
            isinstance(value, dict) and isinstance(value.get("ticket"), int)
            and not isinstance(value.get("ticket"), bool)):
        raise ProtocolError("online_change_result needs a 'value' with an integer 'ticket'")
    if op in (Op.FORCE, Op.RELEASE, Op.RELEASE_ALL):
        if not isinstance(value, dict):
            raise ProtocolError(f"{op.value} needs a 'value' object with 'by'")
        by = value.get("by")
        if not isinstance(by, str) or not by or len(by) > MAX_BY_CHARS:
            raise ProtocolError(f"{op.value} needs a 'by' of 1 to {MAX_BY_CHARS} characters")
        if op is Op.FORCE and "value" not in value:
            raise ProtocolError("force needs a 'value'")
    return request_id, op, name, value


def _check_online_change(value: Any) -> None:
    """The ``value`` of an online_change request: config, dry_run, by."""
    if not isinstance(value, dict):
        raise ProtocolError("online_change needs a 'value' object")
    config, dry_run, by = value.get("config"), value.get("dry_run"), value.get("by")
    if config is not None and (not isinstance(config, str) or len(config) > MAX_PATH_CHARS):
        raise ProtocolError(f"online_change needs a 'config' of at most {MAX_PATH_CHARS} "
                            f"characters, or null")
    if not isinstance(dry_run, bool):
        raise ProtocolError("online_change needs a boolean 'dry_run'")
    if not isinstance(by, str) or not by or len(by) > MAX_BY_CHARS:
        raise ProtocolError(f"online_change needs a 'by' of 1 to {MAX_BY_CHARS} characters")


def online_change_request(config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
    """The ``value`` of an online_change request."""
    return {"config": config, "dry_run": dry_run, "by": by}


def force_request(value: Any, by: str) -> dict[str, Any]:
    """The ``value`` of a force request."""
    return {"value": value, "by": by}


def release_request(by: str) -> dict[str, Any]:
    """The ``value`` of a release or release_all request."""
    return {"by": by}


def encode_answer(request_id: int, result: Any = None, error: BaseException | None = None
                  ) -> bytes:
    """Pickled answer: the result, or the error's class name and message."""
    if error is not None:
        # The nearest class the other side knows: a ValueError subclass stays a
        # ValueError (a 400), never a generic PlcError.
        name = next((c.__name__ for c in type(error).__mro__
                     if ERRORS.get(c.__name__) is c), "PlcError")
        message = error.args[0] if isinstance(error, KeyError) and error.args else str(error)
        return pickle.dumps((request_id, False, name, str(message)), protocol=5)
    return pickle.dumps((request_id, True, result), protocol=5)


def decode_answer(raw: bytes) -> tuple[int, Any]:
    """``(id, result)`` of an answer, or raise the error it carries.

    Raises
    ------
    Exception
        The PLC's exception, same class when it is one of :data:`ERRORS`.
    ProtocolError
        A malformed answer.
    """
    answer = pickle.loads(raw)
    if not isinstance(answer, tuple) or len(answer) < 3 or not isinstance(answer[0], int):
        raise ProtocolError(f"malformed answer {answer!r}")
    if answer[1] is True and len(answer) == 3:
        return answer[0], answer[2]
    if answer[1] is False and len(answer) == 4:
        raise ERRORS.get(str(answer[2]), PlcError)(answer[3])
    raise ProtocolError(f"malformed answer {answer!r}")


def answer_id(raw: bytes) -> int:
    """The request id an answer belongs to (to skip late answers without raising)."""
    answer = pickle.loads(raw)
    if not isinstance(answer, tuple) or not answer or not isinstance(answer[0], int):
        raise ProtocolError(f"malformed answer {answer!r}")
    return answer[0]
