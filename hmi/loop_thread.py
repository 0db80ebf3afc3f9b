"""A server that runs its own asyncio event loop on a thread of its own.

The HMI and the OPC UA server share this life: ``start()`` returns once the server
listens (or raises what stopped it), ``stop()`` shuts it down from any thread and is
idempotent, and the loop's last tasks are ended before it closes. Subclasses give
``_startup`` and ``_shutdown`` (coroutines on the loop) and ``_cannot_start`` (the
message when the address cannot be served).
"""

from __future__ import annotations

import asyncio
import logging
import threading
from types import TracebackType
from typing import Self

from runtime.errors import PlcError

_log = logging.getLogger(__name__)

STOP_TIMEOUT_S = 10.0
"""Bound on a shutdown (s)."""


class LoopThreadServer:
    """Base of the communication servers; see the module docstring.

    Parameters
    ----------
    name
        ``the HMI server``: names it in messages.
    thread_name
        Name of the server thread.
    start_timeout_s
        Bound on the start-up (s).
    """

    def __init__(self, name: str, thread_name: str, start_timeout_s: float) -> None:
        self._name = name
        self._thread_name = thread_name
        self._start_timeout_s = start_timeout_s
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ready = threading.Event()
        self._start_error: BaseException | None = None
        self._port: int | None = None

    def _cannot_start(self, error: BaseException) -> str:
        """The message when the start-up raised ``error`` (address in use, ...)."""
        return f"{self._name} cannot start: {error}"

    async def _startup(self) -> None:
        """Listen (sets ``self._port``); runs on the server's loop."""
        raise NotImplementedError

    async def _shutdown(self) -> None:
        """Close connections and the listener; runs on the server's loop."""
        raise NotImplementedError

    @property
    def running(self) -> bool:
        """Whether the server thread is up and listening."""
        return self._port is not None and self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Start the server thread; return once it listens.

        Raises
        ------
        runtime.errors.PlcError
            Already started, or the address cannot be bound (in use, not local, ...).
        """
        if self._thread is not None:
            raise PlcError(f"{self._name} is already started")
        self._ready.clear()
        self._start_error = None
        self._thread = threading.Thread(target=self._serve, name=self._thread_name,
                                        daemon=True)
        self._thread.start()
        if not self._ready.wait(self._start_timeout_s):
            self.stop()
            raise PlcError(f"{self._name} did not start within {self._start_timeout_s} s")
        if self._start_error is not None:
            error = self._start_error
            self._thread.join(STOP_TIMEOUT_S)
            self._thread = None
            raise PlcError(self._cannot_start(error)) from error

    def stop(self) -> None:
        """Close every connection, stop the thread and release the socket; idempotent."""
        loop, thread = self._loop, self._thread
        if loop is not None and thread is not None and thread.is_alive():
            future = asyncio.run_coroutine_threadsafe(self._shutdown(), loop)
            try:
                future.result(STOP_TIMEOUT_S)
            except Exception:
                _log.exception("%s did not shut down cleanly", self._name)
            loop.call_soon_threadsafe(loop.stop)
        if thread is not None:
            thread.join(STOP_TIMEOUT_S)
        self._thread = None
        self._port = None

    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()

    def _serve(self) -> None:
        """Body of the server thread: own event loop, run until stop()."""
        loop = asyncio.new_event_loop()
        self._loop = loop
        try:
            try:
                loop.run_until_complete(self._startup())
            except BaseException as err:  # handed to start(), which raises it
                self._start_error = err
                loop.run_until_complete(self._shutdown())
                return
            finally:
                self._ready.set()
            loop.run_forever()
        finally:
            # Handlers still finishing (clients that left during the shutdown) end here,
            # not as "Task was destroyed but it is pending" when the loop closes.
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            if pending:
                loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.run_until_complete(loop.shutdown_default_executor())
            loop.close()
            self._loop = None
