"""A CAN receive thread whose bus fails: stopped on the first error, reported once."""

from __future__ import annotations

import threading
from typing import Any

import can

from runtime.drivers.canopen.receive_guard import ReceiveGuard


class FailingBus(can.BusABC):
    """A bus whose adapter is gone: every receive fails."""

    def __init__(self) -> None:
        super().__init__(channel="gone")
        self.calls = 0

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        self.calls += 1
        raise OSError("adapter unplugged")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        raise OSError("adapter unplugged")


def test_the_first_receive_error_stops_the_notifier_and_is_passed_on() -> None:
    bus = FailingBus()
    failures: list[Exception] = []
    done = threading.Event()

    def failed(err: Exception) -> None:
        failures.append(err)
        done.set()

    notifier = can.Notifier(bus, [ReceiveGuard(bus, failed)], timeout=0.01)
    try:
        assert done.wait(5.0)
        threads: list[Any] = [t for t in notifier._readers if isinstance(t, threading.Thread)]
        for t in threads:
            t.join(5.0)
            # Ended, without re-raising on its thread and without spinning on recv.
            assert not t.is_alive()
        assert len(failures) == 1 and "unplugged" in str(failures[0])
        assert bus.calls == 1
    finally:
        notifier.stop()
        bus.shutdown()
