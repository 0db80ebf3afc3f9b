"""Bearer-token check for the HMI's state-changing requests."""

from __future__ import annotations

import hmac
import os
import secrets
from enum import Enum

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
