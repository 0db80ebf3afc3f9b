"""Which ``Host`` and ``Origin`` headers the HMI answers: the defence against other pages.

A web page the operator visits elsewhere can make the browser talk to the HMI in two
ways, and both are refused here with a 403:

- **DNS rebinding**: the page's own name (``attacker.example``) is made to resolve to
  the PLC; the browser then sends ``Host: attacker.example:PORT``. Only the names the
  HMI serves are answered: loopback names, the bound address, this machine's name,
  the names allowed in the project (``hmi.allow_hosts``) or with ``--hmi-allow-host``,
  and IP address literals (a rebinding attack always carries a domain name).
- **Cross-origin requests**: a WebSocket upgrade or a POST sent by a page of another
  origin carries that page's ``Origin``. It must name the same host and port as the
  request's ``Host`` (the page the HMI served itself). Requests without ``Origin``
  (curl, scripts; browsers always send it on these requests) pass on to the token
  check.
"""

from __future__ import annotations

import ipaddress
import socket
from collections.abc import Iterable
from urllib.parse import urlsplit

LOOPBACK_NAMES = frozenset({"localhost", "localhost.localdomain", "127.0.0.1", "::1"})
WILDCARD_HOSTS = frozenset({"", "0.0.0.0", "::"})


def split_host(value: str) -> tuple[str, str] | None:
    """``(name, port)`` of a ``Host`` header value, name lower-case; None if malformed.

    ``[::1]:8080`` gives ``("::1", "8080")``; a missing port gives ``""``.
    """
    value = value.strip()
    if not value or any(c.isspace() for c in value) or "/" in value or "@" in value:
        return None
    if value.startswith("["):
        name, sep, rest = value[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            return None
        port = rest[1:]
    else:
        name, _, port = value.partition(":") if value.count(":") <= 1 else (value, "", "")
    if port and not port.isdigit():
        return None
    name = name.lower().rstrip(".")
    return (name, port) if name else None


def is_ip_literal(name: str) -> bool:
    """Whether ``name`` is an IPv4 or IPv6 address rather than a domain name."""
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` keeps the HMI on this machine (``0.0.0.0`` does not)."""
    name = host.strip("[]").lower()
    if name in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


class OriginPolicy:
    """The ``Host`` names served and the same-origin check.

    Parameters
    ----------
    bound_host
        The address the server binds.
    allow_hosts
        Further names the operator's browsers use (``plc-cell-3.example``).
    """

    def __init__(self, bound_host: str, allow_hosts: Iterable[str] = ()) -> None:
        names = set(LOOPBACK_NAMES)
        names.update(n.strip().lower().rstrip(".") for n in allow_hosts if n.strip())
        bound = bound_host.strip("[]").lower()
        if bound not in WILDCARD_HOSTS:
            names.add(bound)
        if not is_loopback(bound_host):
            # Reached from the network: this machine's own name is a name it serves.
            hostname = socket.gethostname().lower()
            names.update({hostname, f"{hostname}.local"})
        self.names = frozenset(names)
        """Domain names answered (IP literals are always answered)."""

    def host_allowed(self, host_header: str | None) -> bool:
        """Whether a request with this ``Host`` is for a name the HMI serves."""
        if host_header is None:
            return False
        parts = split_host(host_header)
        if parts is None:
            return False
        return parts[0] in self.names or is_ip_literal(parts[0])

    def origin_allowed(self, origin: str | None, host_header: str | None) -> bool:
        """Whether ``Origin`` is absent or the very host and port of the request."""
        if origin is None:
            return True
        try:
            parts = urlsplit(origin.strip())
            origin_port = parts.port
        except ValueError:
            return False
        if parts.scheme not in ("http", "https") or not parts.hostname or host_header is None:
            return False
        host = split_host(host_header)
        if host is None:
            return False
        default = "443" if parts.scheme == "https" else "80"
        port = str(origin_port) if origin_port is not None else default
        return (parts.hostname.lower().rstrip("."), port) == (host[0], host[1] or default)
