"""What the communication process is told to run: a server by name, factory and
arguments (kept apart from the host so that the child process imports it without the
host, and the host imports the child without a cycle)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class ServerSpec:
    """One server to run in the communication process.

    Attributes
    ----------
    name
        Short name (``"hmi"``), the key of its description.
    factory
        ``"module:callable"`` called as ``factory(view, **kwargs)``.
    kwargs
        Picklable keyword arguments.
    """

    name: str
    factory: str
    kwargs: dict[str, Any] = field(default_factory=dict)
