"""What ``plc validate`` checks of a CANopen master's bus before it opens.

The EDS files and mappings are checked by :mod:`runtime.drivers.canopen.validation`;
here the interface name, which python-can resolves only when the bus opens.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def interface_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """An ``interface`` python-can has no backend for (built-in or plug-in)."""
    from can.interfaces import VALID_INTERFACES

    interface = settings.get("interface", "virtual")
    if isinstance(interface, str) and interface not in VALID_INTERFACES:
        known = ", ".join(sorted(VALID_INTERFACES))
        return [("interface", f"expected a python-can interface ({known}), "
                              f"found {interface!r}")]
    return []
