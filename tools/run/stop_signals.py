"""SIGINT, SIGTERM and SIGHUP: the ways an operator or a service manager ends a run.

All three end a run the same way as Ctrl-C: the PLC finishes its cycle, takes its
safe state, and the command writes its report and closes its trace. ``systemd`` and
``docker stop`` send SIGTERM; closing the terminal sends SIGHUP. A second signal more
than a second after the first raises ``KeyboardInterrupt``, which still closes the PLC
(safe state) on its way out but skips the report; one within that second is the same
stop delivered twice (``timeout`` forwards the SIGTERM it got to its child).
"""

from __future__ import annotations

import signal
import threading
import time
from types import FrameType, TracebackType
from typing import Any, Protocol

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

DUPLICATE_WINDOW_S = 1.0
"""A second stop signal within this time of the first is the same stop (s)."""


class Stoppable(Protocol):
    """What a signal stops: a PLC (:meth:`runtime.plc.Plc.request_stop`)."""

    def request_stop(self) -> None:
        """End the run after the current cycle (thread-safe)."""
        ...


class StopSignals:
    """Context manager that turns the stop signals into a clean stop request.

    A signal that arrives before :meth:`attach` (while the machine starts) is kept and
    stops the PLC as soon as it is attached, so a run never starts after it.
    Outside the main thread (signals cannot be caught there) it does nothing.
    """

    def __init__(self) -> None:
        self.received: signal.Signals | None = None
        self._received_at = 0.0
        self._target: Stoppable | None = None
        self._previous: dict[signal.Signals, Any] = {}

    @property
    def requested(self) -> bool:
        """True once a stop signal arrived."""
        return self.received is not None

    def attach(self, target: Stoppable) -> None:
        """Stop ``target`` on the next signal (or now, if one already came)."""
        self._target = target
        if self.received is not None:
            target.request_stop()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.received is not None:
            # The same stop delivered twice at once (``timeout`` or a shell forwarding
            # the signal it got itself) is one stop; an operator's second one cuts it.
            if time.monotonic() - self._received_at < DUPLICATE_WINDOW_S:
                return
            raise KeyboardInterrupt
        self.received = signal.Signals(signum)
        self._received_at = time.monotonic()
        if self._target is not None:
            self._target.request_stop()

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous.clear()
