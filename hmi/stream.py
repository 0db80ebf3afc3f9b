"""The live stream: one WebSocket message per tick to every connected page.

One snapshot, one ``status()`` and one JSON encoding per tick are shared by all
clients, and nothing is read while no page is connected, so the cost on the PLC does
not grow with the number of browsers. Each tick carries the variables the layout's
views need; every ``full_every``-th tick carries all variables, for the table.

Message (JSON text)::

    {"type": "update", "time_s": float, "cycle": int, "full": bool,
     "status": {...PlcView.status()...},
     "values": {name: [value, quality 0/1/2, timestamp_s]}}
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from typing import Any

from aiohttp import WSMsgType, web

from hmi.json_codec import to_json
from hmi.plc_view import PlcView

_log = logging.getLogger(__name__)

SEND_TIMEOUT_S = 2.0
"""A page that has not taken a message within this time is dropped."""


def trim_histograms(status: dict[str, Any]) -> dict[str, Any]:
    """``status`` with each task's histogram cut to its occupied bins.

    A real PLC keeps hundreds of log-spaced bins (1 us .. 10 s), nearly all empty;
    sending them every tick would multiply the message size for nothing. The PLC's
    dictionaries are not modified: changed levels are copied.
    """
    tasks = status.get("tasks")
    if not isinstance(tasks, dict):
        return status
    trimmed: dict[str, Any] = {}
    for name, task in tasks.items():
        hist = task.get("histogram") if isinstance(task, dict) else None
        if isinstance(hist, dict):
            task = {**task, "histogram": _trim_histogram(hist)}
        trimmed[name] = task
    return {**status, "tasks": trimmed}


def _trim_histogram(hist: dict[str, Any]) -> dict[str, Any]:
    edges, counts = hist.get("edges_ms"), hist.get("counts")
    if not (isinstance(edges, list) and isinstance(counts, list)):
        return hist
    if len(edges) != len(counts) + 1:
        return hist
    occupied = [i for i, c in enumerate(counts) if c]
    if not occupied:
        return {**hist, "edges_ms": [], "counts": []}
    first, last = occupied[0], occupied[-1]
    return {**hist, "edges_ms": edges[first : last + 2], "counts": counts[first : last + 1]}


class StreamHub:
    """Serves ``GET /api/stream`` and broadcasts at ``rate_hz``.

    Parameters
    ----------
    plc
        Source of snapshots and status.
    names
        Variables sent on every tick (those the page's views draw).
    rate_hz
        Ticks per second (10-20 Hz is plenty for a human and cheap for the PLC).
    full_every
        Every this many ticks, all variables are sent instead of ``names`` only.
    """

    def __init__(
        self, plc: PlcView, names: list[str], rate_hz: float = 10.0, full_every: int = 5
    ) -> None:
        if not 0.0 < rate_hz <= 100.0:
            raise ValueError(f"expected a stream rate in (0, 100] Hz, found {rate_hz}")
        if full_every < 1:
            raise ValueError(f"expected full_every >= 1, found {full_every}")
        self._plc = plc
        self._names = list(names)
        self.rate_hz = rate_hz
        """Ticks per second."""
        self._period_s = 1.0 / rate_hz
        self._full_every = full_every
        self._clients: set[web.WebSocketResponse] = set()
        self._task: asyncio.Task[None] | None = None
        self._tick = 0
        self.messages_sent = 0
        """Messages handed to clients since start (for tests and diagnostics)."""

    @property
    def client_count(self) -> int:
        """Pages connected now."""
        return len(self._clients)

    def add_routes(self, app: web.Application) -> None:
        """Register ``/api/stream`` and the broadcaster's lifetime on ``app``."""
        app.router.add_get("/api/stream", self.handle)
        app.on_startup.append(self._on_startup)
        app.on_shutdown.append(self._on_shutdown)

    def build_message(self, full: bool) -> str:
        """Encode one tick: status plus the chosen variables of a fresh snapshot."""
        time_s, cycle, values = self._plc.snapshot()
        chosen = values if full else {n: values[n] for n in self._names if n in values}
        message: dict[str, Any] = {
            "type": "update",
            "time_s": time_s,
            "cycle": cycle,
            "full": full,
            "status": trim_histograms(self._plc.status()),
            "values": {n: list(sample) for n, sample in chosen.items()},
        }
        return to_json(message)

    async def handle(self, request: web.Request) -> web.WebSocketResponse:
        """Accept a page, send it a full message at once, then keep it until it leaves."""
        ws = web.WebSocketResponse(heartbeat=20.0)
        await ws.prepare(request)
        try:
            await ws.send_str(self.build_message(full=True))
            self.messages_sent += 1
            # Joined only after the first send, so no tick writes to it concurrently.
            self._clients.add(ws)
            async for msg in ws:
                # The stream is one-way; reading only lets close frames through.
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            self._clients.discard(ws)
        return ws

    async def _on_startup(self, app: web.Application) -> None:
        self._task = asyncio.get_running_loop().create_task(self._run(), name="hmi-stream")

    async def _on_shutdown(self, app: web.Application) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        for ws in list(self._clients):
            await ws.close(code=1001, message=b"server shutdown")
        self._clients.clear()

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        next_tick = loop.time()
        while True:
            next_tick += self._period_s
            # A slow tick is not caught up in a burst: the stream shows the present.
            next_tick = max(next_tick, loop.time())
            await asyncio.sleep(next_tick - loop.time())
            if not self._clients:
                continue
            self._tick += 1
            try:
                text = self.build_message(full=self._tick % self._full_every == 0)
            except Exception:
                _log.exception("HMI stream could not read the PLC")
                continue
            await self._broadcast(text)

    @staticmethod
    async def _send(ws: web.WebSocketResponse, text: str) -> None:
        # The send is created inside the task, so a task cancelled before it starts
        # (server shutdown) leaves no coroutine that was never awaited.
        await asyncio.wait_for(ws.send_str(text), SEND_TIMEOUT_S)

    async def _broadcast(self, text: str) -> None:
        clients = list(self._clients)
        results = await asyncio.gather(
            *(self._send(ws, text) for ws in clients), return_exceptions=True)
        for ws, result in zip(clients, results, strict=True):
            if isinstance(result, BaseException):
                self._clients.discard(ws)
                with contextlib.suppress(Exception):
                    await ws.close()
            else:
                self.messages_sent += 1
