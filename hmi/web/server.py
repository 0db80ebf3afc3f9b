"""The HMI web server: aiohttp on its own event loop in a background thread.

The server only reads the PLC's snapshots and status and queues commands and writes;
the cycle thread never waits for it. JSON encoding happens on the server's thread.

Example
-------
>>> server = HmiServer(plc, layout, port=0)       # doctest: +SKIP
>>> server.start()                                # returns once listening
>>> print(server.url, server.token)
>>> server.stop()
"""

from __future__ import annotations

import logging
from collections.abc import Awaitable, Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from aiohttp import web

from hmi.loop_thread import LoopThreadServer
from hmi.plc_view import PlcView
from hmi.web.api import HmiApi, error_response
from hmi.web.auth import network_exposure_problem, resolve_token
from hmi.web.layout import HmiLayout
from hmi.web.origin_policy import WILDCARD_HOSTS, OriginPolicy
from hmi.web.request_log import install_bad_request_filter
from hmi.web.stream import StreamHub
from runtime.errors import PlcError

_log = logging.getLogger(__name__)

STATIC_DIR = Path(__file__).with_name("static")
"""The page: ``index.html`` and its script and style sheet."""

DEFAULT_STREAM_HZ = 10.0
"""Live stream rate unless told otherwise (messages per second)."""
START_TIMEOUT_S = 30.0
"""Longest wait for the HMI server thread to listen (s)."""

_SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Content-Security-Policy": (
        "default-src 'self'; connect-src 'self' ws: wss:; img-src 'self' data:; "
        "style-src 'self'; script-src 'self'; frame-ancestors 'none'"
    ),
}


class HmiServer(LoopThreadServer):
    """Web HMI of one PLC.

    Parameters
    ----------
    plc
        The PLC to show and command.
    layout
        An :class:`~hmi.web.layout.HmiLayout`, or the parsed ``hmi:`` mapping of the
        project, or ``None`` for no views beyond overview, variables and controls.
    host
        Interface to bind; loopback unless told otherwise.
    port
        TCP port; 0 picks a free one (read it back from :attr:`port`).
    token
        Bearer token for POSTs; else ``$PLC_HMI_TOKEN``; else a random one.
    stream_hz
        Rate of the live stream (messages per second).
    allow_hosts
        Host names served besides those of the layout's ``allow_hosts``, loopback
        names, IP addresses and this machine's name (``--hmi-allow-host``).

    Raises
    ------
    hmi.web.layout.LayoutError
        ``layout`` is a mapping with invalid keys (a ``ValueError``).
    runtime.errors.PlcError
        ``host`` is beyond loopback and no explicit token was given (argument or
        ``$PLC_HMI_TOKEN``).
    """

    def __init__(
        self,
        plc: PlcView,
        layout: HmiLayout | Mapping[str, Any] | None = None,
        host: str = "127.0.0.1",
        port: int = 8080,
        token: str | None = None,
        stream_hz: float = DEFAULT_STREAM_HZ,
        allow_hosts: Iterable[str] = (),
    ) -> None:
        if not 0 <= port <= 65535:
            raise ValueError(f"expected a TCP port in 0..65535, found {port}")
        problem = network_exposure_problem(host, token)
        if problem is not None:
            raise PlcError(problem)
        super().__init__("the HMI server", "hmi-server", START_TIMEOUT_S)
        self._plc = plc
        self.layout = layout if isinstance(layout, HmiLayout) else HmiLayout.from_dict(layout)
        self.host = host
        self.policy = OriginPolicy(host, [*self.layout.allow_hosts, *allow_hosts])
        """The ``Host`` names served and the same-origin check."""
        self._requested_port = port
        self.token = resolve_token(token)
        """Bearer token every POST must carry (print it when the PLC starts)."""
        self._api = HmiApi(plc, self.layout, self.token)
        self.stream = StreamHub(plc, self.layout.names(), rate_hz=stream_hz,
                                max_clients=self.layout.max_clients)
        self._runner: web.AppRunner | None = None

    @property
    def port(self) -> int:
        """The port listened on (the one picked when constructed with port 0)."""
        if self._port is None:
            raise PlcError("the HMI server is not running: call start() first")
        return self._port

    @property
    def url(self) -> str:
        """Address of the page, e.g. ``http://127.0.0.1:8080/``.

        On a wildcard bind (``0.0.0.0``, ``::``) the loopback address of this machine.
        """
        host = self.host if self.host not in WILDCARD_HOSTS else (
            "::1" if self.host == "::" else "127.0.0.1")
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/"

    def describe(self) -> dict[str, Any]:
        """``{"url", "port", "host", "token"}`` (what a communication process reports)."""
        return {"url": self.url, "port": self.port, "host": self.host, "token": self.token}

    def make_app(self) -> web.Application:
        """The aiohttp application (page, API, stream); usable with aiohttp's test tools."""
        app = web.Application(client_max_size=64 * 1024)
        app.middlewares.append(self._origin_middleware)
        self._api.add_routes(app)
        self.stream.add_routes(app)
        app.router.add_get("/", self._index)
        app.router.add_static("/static/", STATIC_DIR, show_index=False)
        app.on_response_prepare.append(self._add_headers)
        return app

    def start(self) -> None:
        """Start the server thread; return once it listens.

        Raises
        ------
        runtime.errors.PlcError
            Already started, or the address cannot be bound (in use, not local, ...).
        """
        super().start()
        _log.info("HMI listening on %s", self.url)

    def _cannot_start(self, error: BaseException) -> str:
        return f"the HMI cannot listen on {self.host}:{self._requested_port}: {error}"

    async def _startup(self) -> None:
        install_bad_request_filter()
        runner = web.AppRunner(
            self.make_app(), access_log=None, handle_signals=False, shutdown_timeout=1.0
        )
        self._runner = runner
        await runner.setup()
        site = web.TCPSite(runner, self.host, self._requested_port)
        await site.start()
        address = runner.addresses[0]
        self._port = int(address[1])

    async def _shutdown(self) -> None:
        runner, self._runner = self._runner, None
        if runner is not None:
            await runner.cleanup()

    @web.middleware
    async def _origin_middleware(
        self, request: web.Request,
        handler: Callable[[web.Request], Awaitable[web.StreamResponse]],
    ) -> web.StreamResponse:
        """403 for a name the HMI does not serve, or another origin's upgrade or POST."""
        host = request.headers.get("Host")
        if not self.policy.host_allowed(host):
            return error_response(403, "unknown Host: this HMI answers only the names it "
                                  "serves (add one with --hmi-allow-host)")
        upgrade = request.headers.get("Upgrade", "").lower() == "websocket"
        if (upgrade or request.method not in ("GET", "HEAD", "OPTIONS")) and \
                not self.policy.origin_allowed(request.headers.get("Origin"), host):
            return error_response(403, "cross-origin request refused")
        return await handler(request)

    async def _index(self, request: web.Request) -> web.FileResponse:
        return web.FileResponse(STATIC_DIR / "index.html")

    async def _add_headers(self, request: web.Request, response: web.StreamResponse) -> None:
        for key, value in _SECURITY_HEADERS.items():
            response.headers.setdefault(key, value)
        if not request.path.startswith("/api"):
            # The page is small; never let a browser keep an old script across upgrades.
            response.headers.setdefault("Cache-Control", "no-cache")
