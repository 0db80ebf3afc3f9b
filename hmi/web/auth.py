"""Bearer-token check for the HMI's state-changing requests."""

from __future__ import annotations

import hmac
import os
import secrets
from enum import Enum

from hmi.web.origin_policy import is_loopback

TOKEN_ENV = "PLC_HMI_TOKEN"
"""Environment variable read when no token is given explicitly."""


class AuthResult(Enum):
    """Outcome of checking an ``Authorization`` header."""

    OK = "ok"
    MISSING = "missing"
    """No ``Authorization: Bearer ...`` header: answered with 401."""
    WRONG = "wrong"
    """A bearer token that does not match: answered with 403."""


def resolve_token(explicit: str | None) -> str:
    """The token to require: the argument, else ``$PLC_HMI_TOKEN``, else a random one.

    An empty string counts as not given, so that ``PLC_HMI_TOKEN=`` cannot switch the
    check off.
    """
    if explicit:
        return explicit
    from_env = os.environ.get(TOKEN_ENV, "")
    if from_env:
        return from_env
    return secrets.token_urlsafe(18)


def check_bearer(header: str | None, token: str) -> AuthResult:
    """Check an ``Authorization`` header value against ``token`` in constant time."""
    if not header:
        return AuthResult.MISSING
    scheme, _, given = header.strip().partition(" ")
    if scheme.lower() != "bearer" or not given.strip():
        return AuthResult.MISSING
    # compare_digest on bytes: on str it refuses non-ASCII input with a TypeError.
    if hmac.compare_digest(given.strip().encode("utf-8"), token.encode("utf-8")):
        return AuthResult.OK
    return AuthResult.WRONG


def explicit_token(explicit: str | None) -> bool:
    """Whether a token was chosen by the operator (argument or ``$PLC_HMI_TOKEN``)."""
    return bool(explicit) or bool(os.environ.get(TOKEN_ENV, ""))


def network_exposure_problem(host: str, explicit: str | None) -> str | None:
    """Why binding ``host`` with this token is refused, or None when it is allowed.

    Beyond loopback anyone on the network can reach the page; a random token printed
    to a terminal is then not a choice the operator made, so an explicit one is
    required.
    """
    if is_loopback(host) or explicit_token(explicit):
        return None
    shown = host or "all interfaces"
    return (f"the HMI on {shown} would be reachable from the network: give an explicit "
            f"token with --hmi-token TOKEN or ${TOKEN_ENV} (or bind 127.0.0.1)")
