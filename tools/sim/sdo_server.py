"""A simulated node's SDO server: canopen's ``LocalNode`` answering from the EDS, and
the integer values it holds."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import canopen
from canopen.nmt import NmtSlave
from canopen.objectdictionary import ObjectDictionary

from runtime.drivers.canopen.object_dictionary import find_variable


class SimLocalNode(canopen.LocalNode):
    """canopen's SDO server without its NMT heartbeat hook.

    canopen's ``LocalNode`` registers its NMT slave's ``on_write``, which starts a
    real-time heartbeat timer when 0x1017 is written; the simulator produces its
    heartbeats itself (on SYNC count, deterministic on the virtual clock), so that
    hook is not registered.
    """

    def add_write_callback(self, callback: Callable[..., Any]) -> None:
        if isinstance(getattr(callback, "__self__", None), NmtSlave):
            return
        super().add_write_callback(callback)  # type: ignore[no-untyped-call]


def stored_value(od: ObjectDictionary, local: canopen.LocalNode | None, index: int,
                 subindex: int) -> int:
    """Integer value of an object as the SDO server holds it (stored or EDS default;
    0 for an object the EDS does not have)."""
    var = find_variable(od, index, subindex)
    if var is None:
        return 0
    if local is not None:
        raw = local.data_store.get(index, {}).get(subindex)
        if raw is not None:
            value = var.decode_raw(raw)
            return int(value) if isinstance(value, (int, float)) else 0
    default = var.default
    return int(default) if isinstance(default, (int, float)) else 0
