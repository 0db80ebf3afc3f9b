"""HMI HTTP API and live stream against the synthetic PLC, over real loopback sockets."""

from __future__ import annotations

import asyncio
import json
import socket
import threading
import urllib.error
import urllib.request
from collections.abc import Iterator
from typing import Any

import aiohttp
import pytest

from hmi.plc_view import PlcView, Snapshot
from hmi.web.auth import TOKEN_ENV, AuthResult, check_bearer, resolve_token
from hmi.web.json_codec import to_json
from hmi.web.server import HmiServer
from runtime.errors import PlcError
from runtime.plc_state import PlcState
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "s3cret-token"


@pytest.fixture(autouse=True)
def no_leaked_threads() -> Iterator[None]:
    before = set(threading.enumerate())
    yield
    leaked = [t for t in threading.enumerate() if t not in before and t.is_alive()]
    assert not leaked, f"threads left running: {leaked}"


@pytest.fixture
def plc() -> DemoPlc:
    return DemoPlc(seed=3)


@pytest.fixture
def server(plc: DemoPlc) -> Iterator[HmiServer]:
    srv = HmiServer(plc, DEMO_LAYOUT, port=0, token=TOKEN, stream_hz=20.0)
    srv.start()
    try:
        yield srv
    finally:
        srv.stop()


def request(
    server: HmiServer,
    method: str,
    path: str,
    body: Any = None,
    token: str | None = None,
    raw: bytes | None = None,
) -> tuple[int, Any]:
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    req = urllib.request.Request(server.url.rstrip("/") + path, data=data, method=method)
    req.add_header("Content-Type", "application/json")
    if token is not None:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=5) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as err:
        with err:
            text = err.read().decode()
        return err.code, json.loads(text)


def test_demo_plc_satisfies_the_protocol(plc: DemoPlc) -> None:
    assert isinstance(plc, PlcView)


def test_start_picks_a_free_port_and_serves_the_page(server: HmiServer) -> None:
    assert server.port > 0
    assert server.url == f"http://127.0.0.1:{server.port}/"
    with urllib.request.urlopen(server.url, timeout=5) as resp:
        html = resp.read().decode()
        assert resp.headers["Content-Security-Policy"].startswith("default-src 'self'")
    assert '<canvas id="tracking-canvas">' in html
    with urllib.request.urlopen(server.url + "static/js/main.js", timeout=5) as resp:
        assert b"openStream" in resp.read()


def test_get_status_needs_no_token(server: HmiServer, plc: DemoPlc) -> None:
    plc.advance(5)
    status, body = request(server, "GET", "/api/status")
    assert status == 200
    assert body["plc_state"] == "RUN"
    assert body["cycles"] == 5
    assert set(body["tasks"]["capsule"]["exec_ms"]) >= {"p50", "p99", "max"}


def test_get_variables_merges_info_and_values_and_filters(server: HmiServer) -> None:
    status, body = request(server, "GET", "/api/variables")
    assert status == 200
    entry = body["sensors.bz_filt_mT"]
    assert len(entry["value"]) == 25
    assert entry["quality_name"] == "GOOD" and entry["unit"] == "mT" and entry["shape"] == [25]
    _, lm = request(server, "GET", "/api/variables?filter=LM.")
    assert lm and all(name.startswith("lm.") for name in lm)
    _, globbed = request(server, "GET", "/api/variables?filter=*_mm")
    assert "lm.x_mm" in globbed and "lm.fitted_mT" not in globbed
    status, one = request(server, "GET", "/api/variables/lm.x_mm")
    assert status == 200 and list(one) == ["lm.x_mm"]
    status, err = request(server, "GET", "/api/variables/no.such")
    assert status == 404 and "no.such" in err["error"]


def test_layout_reports_missing_names(plc: DemoPlc) -> None:
    layout = {**DEMO_LAYOUT, "trends": ["lm.x_mm", "ghost.var"]}
    with HmiServer(plc, layout, port=0, token=TOKEN) as srv:
        status, body = request(srv, "GET", "/api/layout")
    assert status == 200
    assert body["missing"] == ["ghost.var"]
    assert body["tracking"]["ee_size_mm"] == 37.0


def test_post_without_token_is_401_and_wrong_token_403(server: HmiServer, plc: DemoPlc) -> None:
    status, body = request(server, "POST", "/api/command", {"command": "stop"})
    assert status == 401 and "token" in body["error"]
    status, body = request(server, "POST", "/api/command", {"command": "stop"}, token="nope")
    assert status == 403
    status, _ = request(server, "POST", "/api/variables/lowpass.cutoff_hz", {"value": 2}, "x")
    assert status == 403
    plc.advance()
    assert plc.state is PlcState.RUN and plc.applied == []


def test_command_is_queued_then_applied_at_the_cycle_boundary(
    server: HmiServer, plc: DemoPlc
) -> None:
    status, body = request(server, "POST", "/api/command", {"command": "stop"}, TOKEN)
    assert status == 200 and body == {"ok": True, "command": "stop"}
    assert plc.status()["plc_state"] == "RUN"
    plc.advance()
    assert plc.status()["plc_state"] == "STOP"
    _, shown = request(server, "GET", "/api/status")
    assert shown["plc_state"] == "STOP"
    status, body = request(server, "POST", "/api/command", {"command": "stop"}, TOKEN)
    assert status == 409 and "STOP" in body["error"]
    assert request(server, "POST", "/api/command", {"command": "start"}, TOKEN)[0] == 200
    plc.advance()
    assert plc.status()["plc_state"] == "RUN"
    assert plc.applied == [("command", "stop"), ("command", "start")]


@pytest.mark.parametrize(
    ("payload", "fragment"),
    [
        ({"command": "explode"}, "unknown command 'explode'"),
        ({"command": 3}, "expected 'command'"),
        ({"cmd": "stop"}, "expected 'command'"),
        ([1, 2], "expected a JSON object, found list"),
    ],
)
def test_bad_commands_are_400_with_a_message(
    server: HmiServer, payload: Any, fragment: str
) -> None:
    status, body = request(server, "POST", "/api/command", payload, TOKEN)
    assert status == 400
    assert fragment in body["error"]


@pytest.mark.parametrize("raw", [b"{not json", b"", b'{"value": NaN}'])
def test_malformed_bodies_are_400_not_tracebacks(server: HmiServer, raw: bytes) -> None:
    status, body = request(server, "POST", "/api/variables/lowpass.cutoff_hz", token=TOKEN, raw=raw)
    assert status == 400
    assert "Traceback" not in body["error"]


def test_write_checked_then_applied(server: HmiServer, plc: DemoPlc) -> None:
    path = "/api/variables/lowpass.cutoff_hz"
    status, body = request(server, "POST", path, {"value": 500}, TOKEN)
    assert status == 400 and "[0.1, 50.0]" in body["error"] and "500" in body["error"]
    status, body = request(server, "POST", path, {"value": True}, TOKEN)
    assert status == 400
    status, body = request(server, "POST", path, {}, TOKEN)
    assert status == 400 and "'value'" in body["error"]
    status, body = request(server, "POST", path, {"value": 12.5}, TOKEN)
    assert status == 200 and body["value"] == 12.5
    plc.advance()
    _, after = request(server, "GET", "/api/variables/lowpass.cutoff_hz")
    assert after["lowpass.cutoff_hz"]["value"] == 12.5


def test_write_refusals_map_to_status_codes(server: HmiServer) -> None:
    status, body = request(server, "POST", "/api/variables/lm.x_mm", {"value": 1}, TOKEN)
    assert status == 403 and "not writable" in body["error"]
    status, body = request(server, "POST", "/api/variables/ghost", {"value": 1}, TOKEN)
    assert status == 404 and "ghost" in body["error"]


class BrokenPlc(DemoPlc):
    """A PLC whose status blows up and whose values hold NaN and infinities."""

    def status(self) -> dict[str, Any]:
        raise RuntimeError("secret internals")

    def snapshot(self) -> Snapshot:
        time_s, cycle, values = super().snapshot()
        values["lm.x_mm"] = (float("nan"), 2, time_s)
        values["lm.y_mm"] = (float("inf"), 2, time_s)
        return time_s, cycle, values


def test_unexpected_plc_error_is_500_json_and_nan_becomes_null() -> None:
    with HmiServer(BrokenPlc(), None, port=0, token=TOKEN) as srv:
        status, body = request(srv, "GET", "/api/status")
        assert status == 500
        assert "secret internals" not in body["error"]
        status, values = request(srv, "GET", "/api/variables?filter=lm.")
    assert status == 200
    assert values["lm.x_mm"]["value"] is None and values["lm.x_mm"]["quality_name"] == "BAD"
    assert values["lm.y_mm"]["value"] is None


def test_token_sources(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(TOKEN_ENV, "from-env")
    assert resolve_token("given") == "given"
    assert resolve_token(None) == "from-env"
    monkeypatch.setenv(TOKEN_ENV, "")
    first, second = resolve_token(None), resolve_token(None)
    assert first != second and len(first) >= 20
    server = HmiServer(DemoPlc(), None, port=0)
    assert server.token and server.token != "from-env"


def test_check_bearer_cases() -> None:
    assert check_bearer(None, "t") is AuthResult.MISSING
    assert check_bearer("Basic dA==", "t") is AuthResult.MISSING
    assert check_bearer("Bearer ", "t") is AuthResult.MISSING
    assert check_bearer("Bearer t", "t") is AuthResult.OK
    assert check_bearer("bearer t", "t") is AuthResult.OK
    assert check_bearer("Bearer tt", "t") is AuthResult.WRONG
    assert check_bearer("Bearer é", "t") is AuthResult.WRONG


def test_port_in_use_raises_plc_error_and_stop_releases_the_port(plc: DemoPlc) -> None:
    first = HmiServer(plc, None, port=0, token=TOKEN)
    first.start()
    port = first.port
    try:
        with pytest.raises(PlcError, match=str(port)):
            HmiServer(plc, None, port=port, token=TOKEN).start()
    finally:
        first.stop()
    first.stop()  # idempotent
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", port))
    with pytest.raises(PlcError):
        _ = first.port


def test_json_codec_handles_numpy_enums_and_non_finite() -> None:
    np = pytest.importorskip("numpy")
    text = to_json({"a": np.array([1.0, np.nan]), "s": PlcState.RUN, "f": np.float32(0.5)})
    assert json.loads(text) == {"a": [1.0, None], "s": "RUN", "f": 0.5}


async def read_stream(url: str, count: int) -> list[dict[str, Any]]:
    messages: list[dict[str, Any]] = []
    async with (
        aiohttp.ClientSession() as session,
        session.ws_connect(url.replace("http", "ws") + "api/stream") as ws,
    ):
        while len(messages) < count:
            msg = await asyncio.wait_for(ws.receive(), timeout=5)
            assert msg.type == aiohttp.WSMsgType.TEXT
            messages.append(json.loads(msg.data))
    return messages


def test_stream_sends_full_then_layout_values() -> None:
    plc = DemoPlc(seed=2, cycles_per_snapshot=3)
    with HmiServer(plc, DEMO_LAYOUT, port=0, token=TOKEN, stream_hz=50.0) as srv:
        messages = asyncio.run(read_stream(srv.url, 7))
        sent = srv.stream.messages_sent
    first = messages[0]
    assert first["type"] == "update" and first["full"] is True
    assert set(first["values"]) == set(plc.variable_info())
    partial = next(m for m in messages[1:] if not m["full"])
    assert set(partial["values"]) <= set(srv.layout.names())
    assert "sensors.bz_filt_mT" in partial["values"]
    value, quality, _ = partial["values"]["sensors.bz_filt_mT"]
    assert len(value) == 25 and quality == 0
    cycles = [m["cycle"] for m in messages]
    assert cycles == sorted(cycles) and cycles[-1] > cycles[0]
    assert any(m["full"] for m in messages[1:])
    assert messages[-1]["status"]["plc_state"] == "RUN"
    # The last send may still be finishing on the server thread when the client has it.
    assert sent >= 6


def test_bad_constructor_arguments() -> None:
    with pytest.raises(ValueError, match="port"):
        HmiServer(DemoPlc(), None, port=70000)
    with pytest.raises(ValueError, match=r"hmi\.trends"):
        HmiServer(DemoPlc(), {"trends": 3})
    with pytest.raises(ValueError, match="stream rate"):
        HmiServer(DemoPlc(), None, stream_hz=0)
