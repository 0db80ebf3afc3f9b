"""The HMI against hostile clients: other origins, DNS rebinding, slow readers, floods.

Against the synthetic PLC over real loopback sockets (never another address: the
wildcard bind is only constructed, never started). Waits are bounded polls.
"""

from __future__ import annotations

import asyncio
import base64
import fnmatch
import http.client
import json
import logging
import os
import socket
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
from waiting import wait_for

from hmi.web import api
from hmi.web.auth import TOKEN_ENV, network_exposure_problem
from hmi.web.origin_policy import OriginPolicy, is_loopback, split_host
from hmi.web.server import HmiServer
from runtime.errors import PlcError
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "hardening-token"
WAIT_S = 20.0
ROOT = Path(__file__).resolve().parents[1]


def _wait_for(what: str, condition: Callable[[], bool]) -> None:
    wait_for(what, condition, WAIT_S)


@pytest.fixture
def server() -> Iterator[HmiServer]:
    layout = {**DEMO_LAYOUT, "allow_hosts": ["plc-cell.example"], "max_clients": 3}
    with HmiServer(DemoPlc(seed=4, cycles_per_snapshot=1), layout, port=0, token=TOKEN,
                   stream_hz=100.0, allow_hosts=["hmi.example"]) as srv:
        yield srv


def _http(srv: HmiServer, method: str, path: str, headers: dict[str, str],
          body: Any = None) -> tuple[int, Any]:
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=10)
    try:
        # skip_host: the test sets Host itself, as a rebinding page's browser would.
        conn.putrequest(method, path, skip_host=True)
        data = b"" if body is None else json.dumps(body).encode()
        for key, value in {**headers, "Content-Length": str(len(data))}.items():
            conn.putheader(key, value)
        conn.endheaders(data)
        resp = conn.getresponse()
        raw = resp.read()
        return resp.status, json.loads(raw) if raw.startswith(b"{") else raw
    finally:
        conn.close()


# -- Host and Origin --------------------------------------------------------------------


def test_host_header_must_name_a_served_host(server: HmiServer) -> None:
    port = server.port
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"LOCALHOST.:{port}",
                 f"[::1]:{port}", f"plc-cell.example:{port}", f"hmi.example:{port}",
                 f"10.1.2.3:{port}"):
        code, _ = _http(server, "GET", "/api/status", {"Host": host})
        assert code == 200, host
    for host in (f"attacker.example:{port}", "evil", "", "a b", "127.0.0.1:x"):
        code, body = _http(server, "GET", "/api/status", {"Host": host})
        assert code == 403 and "Host" in body["error"], host
    code, _ = _http(server, "GET", "/", {"Host": f"attacker.example:{port}"})
    assert code == 403  # the page too, not only the API


def test_posts_from_another_origin_are_refused_even_with_the_token(server: HmiServer) -> None:
    host = f"127.0.0.1:{server.port}"
    auth = {"Host": host, "Authorization": f"Bearer {TOKEN}",
            "Content-Type": "application/json"}
    for origin in ("https://evil.example", "null", f"http://localhost:{server.port}",
                   f"http://127.0.0.1:{server.port + 1}"):
        code, body = _http(server, "POST", "/api/command", {**auth, "Origin": origin},
                           {"command": "stop"})
        assert code == 403 and "cross-origin" in body["error"], origin
    code, _ = _http(server, "POST", "/api/command",
                    {**auth, "Origin": f"http://{host}"}, {"command": "stop"})
    assert code == 200
    # A cross-origin GET is only a read the browser keeps from the page: no CORS header.
    code, _ = _http(server, "GET", "/api/status", {"Host": host, "Origin": "https://x.example"})
    assert code == 200


def _ws_upgrade(server: HmiServer, origin: str | None) -> bytes:
    """Status line of a raw WebSocket upgrade to /api/stream."""
    key = base64.b64encode(os.urandom(16)).decode()
    lines = ["GET /api/stream HTTP/1.1", f"Host: 127.0.0.1:{server.port}",
             "Upgrade: websocket", "Connection: Upgrade", f"Sec-WebSocket-Key: {key}",
             "Sec-WebSocket-Version: 13"]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
        sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return sock.recv(200).split(b"\r\n", 1)[0]


def test_websocket_upgrade_from_another_origin_is_refused(server: HmiServer) -> None:
    assert b" 403 " in _ws_upgrade(server, "https://evil.example")
    assert b" 101 " in _ws_upgrade(server, f"http://127.0.0.1:{server.port}")
    assert b" 101 " in _ws_upgrade(server, None)  # not a browser: no Origin


def test_origin_policy_parsing() -> None:
    assert split_host("[::1]:8080") == ("::1", "8080")
    assert split_host("Example.COM.") == ("example.com", "")
    assert split_host("::1") == ("::1", "")
    assert split_host("x:y") is None and split_host("a/b") is None and split_host("") is None
    policy = OriginPolicy("127.0.0.1")
    assert not policy.host_allowed(None)
    assert policy.origin_allowed("http://127.0.0.1", "127.0.0.1:80")
    assert policy.origin_allowed("https://127.0.0.1", "127.0.0.1:443")
    assert not policy.origin_allowed("http://127.0.0.1:99999", "127.0.0.1:80")
    assert not policy.origin_allowed("ftp://127.0.0.1", "127.0.0.1")
    assert socket.gethostname().lower() in OriginPolicy("0.0.0.0").names
    assert socket.gethostname().lower() not in OriginPolicy("127.0.0.1").names


# -- beyond loopback --------------------------------------------------------------------


def test_binding_beyond_loopback_needs_an_explicit_token(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(TOKEN_ENV, raising=False)
    assert is_loopback("127.0.0.5") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("") and not is_loopback("10.0.0.1")
    assert network_exposure_problem("127.0.0.1", None) is None
    with pytest.raises(PlcError, match="reachable from the network"):
        HmiServer(DemoPlc(), None, host="0.0.0.0", port=0)
    # Constructed only (never started: tests stay on loopback).
    server = HmiServer(DemoPlc(), None, host="0.0.0.0", port=0, token="chosen")
    server._port = 8080
    assert server.url == "http://127.0.0.1:8080/"
    monkeypatch.setenv(TOKEN_ENV, "from-env")
    assert network_exposure_problem("0.0.0.0", None) is None


def test_plc_run_refuses_a_wildcard_hmi_without_a_token(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from tools.cli import main

    monkeypatch.delenv(TOKEN_ENV, raising=False)
    demo = str(ROOT / "io_config" / "demo_standard_blocks.yaml")
    code = main(["run", demo, "--virtual-time", "--duration", "0.1", "--hmi", "0.0.0.0:0",
                 "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--hmi:1:1: hmi:" in err and "--hmi-token" in err and "Traceback" not in err


# -- bounded memory -----------------------------------------------------------------


def test_many_distinct_filters_do_not_grow_a_cache(server: HmiServer) -> None:
    before = fnmatch._compile_pattern.cache_info().currsize  # type: ignore[attr-defined]
    host = {"Host": f"127.0.0.1:{server.port}"}
    for i in range(300):
        code, _ = _http(server, "GET", f"/api/variables?filter=*{i:04d}{'x' * 150}*", host)
        assert code == 200
    assert fnmatch._compile_pattern.cache_info().currsize == before  # type: ignore[attr-defined]
    assert api._glob.cache_info().currsize <= 32
    code, body = _http(server, "GET", f"/api/variables?filter=*{'y' * 300}", host)
    assert code == 400 and "filter longer" in body["error"]
    code, only = _http(server, "GET", "/api/variables?filter=lm.*_MM", host)
    assert code == 200 and "lm.x_mm" in only and "lm.fitted_mT" not in only


def test_a_page_that_never_reads_is_dropped(server: HmiServer,
                                            caplog: pytest.LogCaptureFixture) -> None:
    key = base64.b64encode(os.urandom(16)).decode()
    sock = socket.socket()
    # A small receive window, so the server's bounded buffers fill quickly.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect(("127.0.0.1", server.port))
    try:
        sock.sendall((f"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n"
                      f"Upgrade: websocket\r\nConnection: Upgrade\r\n"
                      f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        _wait_for("the stuck page to be dropped", lambda: server.stream.dropped >= 1)
        assert server.stream.client_count == 0
    finally:
        sock.close()
    # The HMI still stops cleanly (Python 3.11's wait_for once swallowed the stop's
    # cancel here: the stop hung until its timeout and left the thread behind).
    thread = server._thread
    server.stop()
    assert thread is not None and not thread.is_alive()
    assert "did not shut down cleanly" not in caplog.text


async def _follow(url: str, count: int) -> int:
    async with aiohttp.ClientSession() as session, session.ws_connect(url) as ws:
        got = 0
        while got < count:
            msg = await asyncio.wait_for(ws.receive(), timeout=10)
            assert msg.type == aiohttp.WSMsgType.TEXT
            got += 1
        return got


async def _over_the_limit(url: str) -> tuple[list[int], int]:
    async with aiohttp.ClientSession() as session:
        sockets = [await session.ws_connect(url) for _ in range(3)]
        try:
            with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
                await session.ws_connect(url)
            for ws in sockets:
                await asyncio.wait_for(ws.receive(), timeout=10)
            return [0 if ws.closed else 1 for ws in sockets], refused.value.status
        finally:
            for ws in sockets:
                await ws.close()


def test_connection_limit_from_the_layout(server: HmiServer) -> None:
    url = server.url + "api/stream"
    open_flags, status = asyncio.run(_over_the_limit(url))
    assert status == 503 and open_flags == [1, 1, 1]
    assert server.stream.refused == 1
    _wait_for("the pages to leave", lambda: server.stream.client_count == 0)
    assert asyncio.run(_follow(url, 3)) == 3  # a slot is free again


# -- log noise ------------------------------------------------------------------------


def test_over_long_request_lines_log_one_line_not_a_traceback(
        server: HmiServer, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger="aiohttp")
    answers = []
    for _ in range(3):
        with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
            sock.sendall(b"GET /" + b"a" * 9000 + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            answers.append(sock.recv(100))
    assert all(b" 400 " in a for a in answers)
    _wait_for("the log record", lambda: any(r.name == "aiohttp.server" for r in caplog.records))
    records = [r for r in caplog.records if r.name == "aiohttp.server"]
    assert len(records) == 1, [r.getMessage() for r in records]  # then rate-limited
    record = records[0]
    assert record.exc_info is None and record.levelname == "WARNING"
    assert "\n" not in record.getMessage() and "malformed request" in record.getMessage()
