"""No request body, and nothing a compromised HMI process sends, gives a 500 or a crash.

Two surfaces: the HTTP API's state-changing routes (any JSON or bytes, with the right
token) and the PLC side of the request pipe of the communication process (any bytes
where a request should be), which must always answer a well-formed refusal.
"""

from __future__ import annotations

import http.client
import json
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hmi.comm.host import CommProcessHost
from hmi.comm.protocol import (
    ERRORS,
    Op,
    ProtocolError,
    decode_answer,
    encode_request,
    force_request,
    release_request,
)
from hmi.comm.server_spec import ServerSpec
from hmi.web.server import HmiServer
from runtime.errors import PlcError
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "fuzz-token"
FUZZ = settings(max_examples=120, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20),
                    st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=20))
trees = st.recursive(scalars, lambda children: st.one_of(
    st.lists(children, max_size=4),
    st.dictionaries(st.text(max_size=10), children, max_size=4)), max_leaves=20)
bodies = st.one_of(
    trees.map(lambda t: json.dumps(t).encode()),
    st.dictionaries(st.sampled_from(["command", "value", "name", "all", "user"]), trees,
                    max_size=4)
    .map(lambda d: json.dumps(d).encode()),
    st.fixed_dictionaries({"name": st.sampled_from(["tracking.enable", "lm.x_mm", "ghost"]),
                           "value": trees}).map(lambda d: json.dumps(d).encode()),
    st.binary(max_size=200))
paths = st.sampled_from(["/api/command", "/api/variables/lowpass.cutoff_hz",
                         "/api/variables/tracking.enable", "/api/variables/lm.x_mm",
                         "/api/variables/ghost", "/api/variables/a%00b", "/api/forces",
                         "/api/forces/release"])


@pytest.fixture(scope="module")
def server() -> Iterator[HmiServer]:
    with HmiServer(DemoPlc(seed=5), DEMO_LAYOUT, port=0, token=TOKEN) as srv:
        yield srv


def _post(srv: HmiServer, path: str, body: bytes) -> tuple[int, Any]:
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=10)
    try:
        conn.request("POST", path, body=body, headers={
            "Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"})
        resp = conn.getresponse()
        return resp.status, json.loads(resp.read())
    finally:
        conn.close()


@FUZZ
@given(path=paths, body=bodies)
def test_api_bodies_get_2xx_or_4xx_json(server: HmiServer, path: str, body: bytes) -> None:
    code, answer = _post(server, path, body)
    assert code in (200, 400, 403, 404, 409), (code, answer)
    if code != 200:
        assert isinstance(answer["error"], str) and "Traceback" not in answer["error"]


@pytest.fixture(scope="module")
def host() -> CommProcessHost:
    # Never started: the PLC side of the pipe is exercised directly.
    return CommProcessHost(DemoPlc(seed=6), [ServerSpec("hmi", "hmi.web.server:HmiServer")])


def _answer(host: CommProcessHost, raw: bytes) -> Any:
    return decode_answer(host._answer(raw))[1]


@FUZZ
@given(raw=st.one_of(st.binary(max_size=300), trees.map(lambda t: json.dumps(t).encode())))
def test_any_pipe_request_gets_a_well_formed_answer(host: CommProcessHost, raw: bytes) -> None:
    try:
        _answer(host, raw)
    except tuple(ERRORS.values()) as err:
        assert isinstance(str(err), str)


@FUZZ
@given(op=st.sampled_from([Op.COMMAND, Op.WRITE, Op.FORCE, Op.RELEASE, Op.RELEASE_ALL]),
       name=st.text(max_size=30), value=trees)
def test_pipe_commands_and_writes_are_checked_by_the_plc(
        host: CommProcessHost, op: Op, name: str, value: Any) -> None:
    if op is Op.FORCE:
        value = force_request(value, "fuzz")
    elif op in (Op.RELEASE, Op.RELEASE_ALL):
        value = release_request("fuzz")
    try:
        _answer(host, encode_request(1, op, name, value))
    except (PlcError, ValueError, TypeError, PermissionError, KeyError) as err:
        assert not isinstance(err, ProtocolError)
