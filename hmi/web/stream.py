"""The live stream: one WebSocket message per tick to every connected page.

One snapshot, one ``status()`` and one JSON encoding per tick are shared by all
clients, and nothing is read while no page is connected, so the cost on the PLC does
not grow with the number of browsers. Each tick carries the variables the layout's
views need and those any connected client watches (the page's watch window, ``plc
watch``); every ``full_every``-th tick carries all variables, for the table.

Memory per client is bounded: each page has a send queue of :data:`SEND_QUEUE`
messages and a kernel send buffer of :data:`SOCKET_SEND_BUFFER` bytes; a page whose
queue is full, or that has not taken one message within :data:`SEND_TIMEOUT_S`, is
dropped (it reconnects and gets a full message), and so is one that does not answer
a ping within :data:`HEARTBEAT_S` / 2. At most ``max_clients`` pages are
served at once; one more is answered 503.

Message (JSON text)::

    {"type": "update", "time_s": float, "cycle": int, "full": bool,
     "status": {...PlcView.status()...},
     "values": {name: [value, quality 0/1/2, timestamp_s]}}

A client may send (JSON text) the variables it watches, replacing what it sent before;
from the next tick on every message carries them (names the PLC lacks are left out)::

    {"type": "watch", "names": [name, ...]}

At most :data:`MAX_WATCH_NAMES` names of at most :data:`MAX_NAME_CHARS` characters;
anything else is answered ``{"type": "watch_refused", "error": "..."}`` and changes
nothing. A message longer than :data:`MAX_CLIENT_MESSAGE` bytes closes the socket.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import socket
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from aiohttp import WSMsgType, web

from hmi.plc_view import PlcView
from hmi.web.api import error_response
from hmi.web.json_codec import to_json

_log = logging.getLogger(__name__)

SEND_TIMEOUT_S = 1.0
"""A page that has not taken a message within this time is dropped."""
SEND_QUEUE = 4
"""Messages waiting for one page at most; a page further behind is dropped."""
SOCKET_SEND_BUFFER = 256 * 1024
"""Kernel send buffer per page (bytes): without it Linux grows it to several MB."""
CLOSE_TIMEOUT_S = 1.0
HEARTBEAT_S = 6.0
"""WebSocket ping period; a page that has not answered within half of it is dropped.

A browser answers pings by itself; a client that never reads never does, and the
pings catch it once the kernel buffers (on its side too) hide the backlog from the
send queue."""
MAX_WATCH_NAMES = 64
"""Variables one client may watch."""
MAX_NAME_CHARS = 200
"""Longest name a client may watch (a variable name is far shorter)."""
MAX_CLIENT_MESSAGE = 32 * 1024
"""Longest message a client may send (bytes); a longer one closes its socket."""


@dataclass(eq=False)
class _Client:
    """One page: its socket, its bounded queue and the task that feeds it."""

    ws: web.WebSocketResponse
    request: web.Request
    queue: asyncio.Queue[str] = field(default_factory=lambda: asyncio.Queue(SEND_QUEUE))
    sender: asyncio.Task[None] | None = None
    watched: frozenset[str] = frozenset()
    """The variables this client asked for on every tick."""


def with_snapshot_forces(status: dict[str, Any], values: Mapping[str, Any]
                         ) -> dict[str, Any]:
    """``status`` whose forced names are those of the snapshot ``values`` (a
    :class:`runtime.plc_snapshots.SnapshotValues`), so that the page marks a value
    forced in the message that carries its forced value; as it is for a view whose
    snapshots carry no names."""
    forced = getattr(values, "forced", None)
    forces = status.get("forces")
    if forced is None or not isinstance(forces, dict):
        return status
    names = list(forced)
    suspended = [n for n in forces.get("suspended", ()) if n in forced]
    return {**status, "forces": {**forces, "count": len(names), "names": names,
                                 "suspended": suspended}}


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
    max_clients
        Pages served at once.
    """

    def __init__(
        self, plc: PlcView, names: list[str], rate_hz: float = 10.0, full_every: int = 5,
        max_clients: int = 20,
    ) -> None:
        if not 0.0 < rate_hz <= 100.0:
            raise ValueError(f"expected a stream rate in (0, 100] Hz, found {rate_hz}")
        if full_every < 1:
            raise ValueError(f"expected full_every >= 1, found {full_every}")
        if max_clients < 1:
            raise ValueError(f"expected max_clients >= 1, found {max_clients}")
        self.max_clients = max_clients
        """Pages served at once."""
        self._admitted = 0
        self._plc = plc
        self._names = list(names)
        self._tick_names = list(self._names)
        """``names`` and then what the clients watch beyond them: the names of a tick."""
        self.rate_hz = rate_hz
        """Ticks per second."""
        self._period_s = 1.0 / rate_hz
        self._full_every = full_every
        self._clients: set[_Client] = set()
        self._task: asyncio.Task[None] | None = None
        self._stopping = False
        self._tick = 0
        self.messages_sent = 0
        """Messages handed to clients since start (for tests and diagnostics)."""
        self.dropped = 0
        """Pages dropped for falling behind."""
        self.refused = 0
        """Pages refused because ``max_clients`` were connected."""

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
        chosen = values if full else {n: values[n] for n in self._tick_names if n in values}
        message: dict[str, Any] = {
            "type": "update",
            "time_s": time_s,
            "cycle": cycle,
            "full": full,
            "status": with_snapshot_forces(trim_histograms(self._plc.status()), values),
            "values": {n: list(sample) for n, sample in chosen.items()},
        }
        return to_json(message)

    async def handle(self, request: web.Request) -> web.StreamResponse:
        """Accept a page, send it a full message at once, then keep it until it leaves."""
        if self._admitted >= self.max_clients:
            self.refused += 1
            return error_response(503, f"the HMI serves {self.max_clients} live pages at "
                                  "most; close one and reload")
        self._admitted += 1
        try:
            # timeout: how long a close waits for the page's close frame (aiohttp's
            # default, 10 s, held a stuck page's handler and so the HMI's stop).
            ws = web.WebSocketResponse(heartbeat=HEARTBEAT_S, timeout=CLOSE_TIMEOUT_S,
                                       max_msg_size=MAX_CLIENT_MESSAGE)
            _limit_send_buffer(request)
            await ws.prepare(request)
            client = _Client(ws, request)
            await asyncio.wait_for(ws.send_str(self.build_message(full=True)), SEND_TIMEOUT_S)
            self.messages_sent += 1
            # Joined only after the first send, so no tick writes to it concurrently.
            client.sender = asyncio.get_running_loop().create_task(
                self._feed(client), name="hmi-stream-client")
            self._clients.add(client)
            try:
                async for msg in ws:
                    # Besides close frames, a client sends only what it watches.
                    if msg.type == WSMsgType.ERROR:
                        break
                    if msg.type == WSMsgType.TEXT:
                        self._on_client_text(client, msg.data)
            finally:
                self._clients.discard(client)
                if client.watched:
                    self._update_tick_names()
                client.sender.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await client.sender
        except (TimeoutError, ConnectionError):
            # Gone, or stuck before it took its first message: cut it off.
            transport = request.transport
            if transport is not None:
                transport.abort()
        finally:
            self._admitted -= 1
        return ws

    def _on_client_text(self, client: _Client, text: str) -> None:
        """Take a client's ``watch`` message, or queue the reason it is refused."""
        names, problem = parse_watch(text)
        if names is None:
            with contextlib.suppress(asyncio.QueueFull):
                # Behind by a full queue already: the sender drops it anyway.
                client.queue.put_nowait(to_json({"type": "watch_refused", "error": problem}))
            return
        if names != client.watched:
            client.watched = names
            self._update_tick_names()

    def _update_tick_names(self) -> None:
        """The names of a tick: the views' and, after them, every client's watched ones."""
        watched: set[str] = set()
        for client in self._clients:
            watched |= client.watched
        self._tick_names = [*self._names, *sorted(watched.difference(self._names))]

    @property
    def tick_names(self) -> list[str]:
        """The variables every tick carries now (the views' and the watched ones)."""
        return list(self._tick_names)

    async def _on_startup(self, app: web.Application) -> None:
        self._stopping = False
        self._task = asyncio.get_running_loop().create_task(self._run(), name="hmi-stream")

    async def _on_shutdown(self, app: web.Application) -> None:
        # The flag as well as the cancel: Python 3.11's wait_for swallows a cancel that
        # arrives as its timeout expires (a stuck page being closed by _close), and the
        # tick loop then slept on with the shutdown waiting for it (10 s, then a thread
        # left behind).
        self._stopping = True
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        clients = list(self._clients)
        self._clients.clear()
        for client in clients:
            if client.sender is not None:
                client.sender.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await client.sender
            await self._close(client, 1001, b"server shutdown")

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        next_tick = loop.time()
        while not self._stopping:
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

    async def _feed(self, client: _Client) -> None:
        """Body of a page's sender task: its queue, one message at a time."""
        while True:
            text = await client.queue.get()
            try:
                await asyncio.wait_for(client.ws.send_str(text), SEND_TIMEOUT_S)
            except (TimeoutError, ConnectionError, RuntimeError):
                await self._drop(client)
                return
            self.messages_sent += 1

    async def _broadcast(self, text: str) -> None:
        for client in list(self._clients):
            try:
                client.queue.put_nowait(text)
            except asyncio.QueueFull:
                await self._drop(client)

    async def _drop(self, client: _Client) -> None:
        if client not in self._clients:
            return
        self._clients.discard(client)
        self.dropped += 1
        await self._close(client, 1008, b"too slow")

    @staticmethod
    async def _close(client: _Client, code: int, message: bytes) -> None:
        """Close a page; one that does not even take the close frame is cut off."""
        try:
            await asyncio.wait_for(client.ws.close(code=code, message=message),
                                   CLOSE_TIMEOUT_S)
        except (TimeoutError, ConnectionError, RuntimeError):
            transport = client.request.transport
            if transport is not None:
                transport.abort()


def parse_watch(text: str) -> tuple[frozenset[str], None] | tuple[None, str]:
    """The names of a client's ``watch`` message, or ``(None, why it is refused)``."""
    try:
        message = json.loads(text)
    except (ValueError, RecursionError):
        return None, "expected a JSON object {\"type\": \"watch\", \"names\": [...]}"
    if not isinstance(message, dict) or message.get("type") != "watch":
        return None, "expected {\"type\": \"watch\", \"names\": [...]}"
    names = message.get("names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        return None, "expected 'names' to be a list of variable names"
    if len(names) > MAX_WATCH_NAMES:
        return None, f"{len(names)} names: a client watches {MAX_WATCH_NAMES} at most"
    long = next((n for n in names if not 0 < len(n) <= MAX_NAME_CHARS), None)
    if long is not None:
        return None, f"expected names of 1 to {MAX_NAME_CHARS} characters, found " \
                     f"{long[:40]!r}"
    return frozenset(names), None


def _limit_send_buffer(request: web.Request) -> None:
    """Fix the kernel send buffer of the page's socket (stops Linux autotuning it up)."""
    transport = request.transport
    sock = transport.get_extra_info("socket") if transport is not None else None
    if sock is not None:
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SOCKET_SEND_BUFFER)
