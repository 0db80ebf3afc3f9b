"""A Modbus reply must answer the request it follows: function code, unit id, transaction
id and length. Anything else is a protocol fault, never data (a gateway that mixes up
two devices, a server bug, or a hostile peer)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from runtime.drivers.modbus.link import ExchangeError, Failure, checked

EXCEPTION_BIT = 0x80
"""Set in the function code of an exception response."""


@dataclass(frozen=True)
class Expected:
    """What the reply to one request must carry.

    Attributes
    ----------
    function_code
        Request function code (1..6, 15, 16).
    device_id
        Unit id of the request.
    count
        Registers or bits asked for (reads), written (FC15/16), or None.
    address
        Start address of a write, echoed by FC5/6/15/16 replies; None for reads.
    transaction_id
        Transaction id of the request (Modbus TCP), None when not known.
    """

    function_code: int
    device_id: int
    count: int | None = None
    address: int | None = None
    transaction_id: int | None = None


def check_reply(response: Any, expected: Expected, what: str) -> Any:
    """Return ``response`` when it answers the request, else raise a protocol failure.

    An exception response (function code | 0x80) of the right function is reported as
    the device's exception, as :func:`runtime.drivers.modbus.link.checked` does.

    Raises
    ------
    ExchangeError
        ``Failure.PROTOCOL`` naming what differs, or ``Failure.EXCEPTION``.
    """
    if response is None:
        raise ExchangeError(Failure.PROTOCOL, f"{what}: no response object")
    fc = int(getattr(response, "function_code", 0) or 0)
    if fc & ~EXCEPTION_BIT != expected.function_code:
        raise ExchangeError(Failure.PROTOCOL, f"{what}: reply with function code {fc & 0x7F} "
                                              f"to a function {expected.function_code} request")
    dev = getattr(response, "dev_id", None)
    if dev is not None and expected.device_id != 0 and int(dev) != expected.device_id:
        raise ExchangeError(Failure.PROTOCOL, f"{what}: reply from unit id {dev}, "
                                              f"expected {expected.device_id}")
    tid = getattr(response, "transaction_id", None)
    if (expected.transaction_id is not None and tid is not None
            and int(tid) != expected.transaction_id):
        raise ExchangeError(Failure.PROTOCOL, f"{what}: reply with transaction id {tid}, "
                                              f"expected {expected.transaction_id}")
    checked(response, what)
    _check_length(response, expected, what)
    return response


def _check_length(response: Any, expected: Expected, what: str) -> None:
    fc, count = expected.function_code, expected.count
    if count is None:
        return
    if fc in (3, 4):
        n = len(getattr(response, "registers", []) or [])
        if n != count:
            raise ExchangeError(Failure.PROTOCOL, f"{what}: reply with {n} registers, "
                                                  f"expected {count}")
    elif fc in (1, 2):
        # Bits come in whole bytes: 1..7 padding bits, never fewer than asked for.
        n = len(getattr(response, "bits", []) or [])
        if not count <= n < count + 8:
            raise ExchangeError(Failure.PROTOCOL, f"{what}: reply with {n} bits, "
                                                  f"expected {count} (padded to bytes)")
    elif fc in (15, 16):
        n = int(getattr(response, "count", count) or 0)
        if n != count:
            raise ExchangeError(Failure.PROTOCOL, f"{what}: reply acknowledges {n} "
                                                  f"values, {count} were written")
    if expected.address is not None and fc in (5, 6, 15, 16):
        addr = int(getattr(response, "address", expected.address) or 0)
        if addr != expected.address:
            raise ExchangeError(Failure.PROTOCOL, f"{what}: reply for address {addr}, "
                                                  f"expected {expected.address}")
