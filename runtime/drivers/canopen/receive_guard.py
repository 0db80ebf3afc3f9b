"""The end of a CAN receive thread that failed: one report, no traceback, no spinning.

python-can's ``Notifier`` re-raises an error of ``bus.recv`` in its thread (a traceback on
the operator's console) unless a listener handles it, and a handled error lets it call
``recv`` again at once (a closed adapter or bridge fails every time: a busy loop). The
guard handles the first error by stopping the notifier without joining (it runs on the
notifier's own thread) and hands the error to the driver, which reports it from the
cycle as a ``bus_error``; the lost frames then show as PDO timeouts and lost heartbeats.
"""

from __future__ import annotations

from collections.abc import Callable

import can


class ReceiveGuard(can.Listener):
    """Stop the notifiers of ``bus`` on the first receive error; pass it to ``on_failure``.

    Give it to the notifier at construction (canopen: ``network.listeners`` before
    ``connect``), so that no error comes before it listens.

    Parameters
    ----------
    bus
        The bus whose notifier calls this listener.
    on_failure
        Called once, on the notifier's thread, with the error (keep it short).
    """

    def __init__(self, bus: can.BusABC, on_failure: Callable[[Exception], None]) -> None:
        self._bus = bus
        self._on_failure = on_failure
        self._failed = False

    def on_message_received(self, msg: can.Message) -> None:
        """Frames are the other listeners' business."""

    def on_error(self, exc: Exception) -> None:
        """Stop receiving (no join: this is the notifier's thread) and pass ``exc`` on."""
        if self._failed:
            return
        self._failed = True
        for notifier in can.Notifier.find_instances(self._bus):
            notifier.stop(timeout=0.0)
        self._on_failure(exc)
