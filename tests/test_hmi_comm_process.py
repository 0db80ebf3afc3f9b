"""The HMI in its own process: shared-memory snapshots, the request pipe, restarts.

The PLC side is the synthetic :class:`DemoPlc` (its ``advance()`` is the cycle
boundary and publishes to the snapshot sinks, as ``Plc`` does); the HMI process is a
real child process serving on a free loopback port. Waits are bounded polls for a
state, never timing checks.
"""

from __future__ import annotations

import inspect
import json
import os
import pickle
import signal
import struct
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from multiprocessing import Pipe
from typing import Any

import pytest
from waiting import wait_for

from hmi.comm.host import CommProcessHost
from hmi.comm.plc_proxy import PlcViewProxy
from hmi.comm.protocol import (
    Op,
    ProtocolError,
    answer_id,
    decode_answer,
    decode_request,
    encode_answer,
    encode_request,
)
from hmi.comm.server_spec import ServerSpec
from hmi.plc_view import PlcView
from runtime.errors import BindingError, PlcError, StateError
from runtime.snapshot_channel import HEADER_BYTES, SnapshotReader, SnapshotWriter
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "comm-process-token"
WAIT_S = 20.0


def _wait_for(what: str, condition: Callable[[], bool]) -> None:
    wait_for(what, condition, WAIT_S)


def _request(url: str, body: Any = None, token: str | None = None) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method="GET" if body is None else "POST")
    req.add_header("Content-Type", "application/json")
    if token is not None:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as err:
        with err:
            return err.code, json.loads(err.read())


# -- the snapshot block ---------------------------------------------------------------


def test_snapshot_block_round_trip_and_cache() -> None:
    writer = SnapshotWriter(capacity=4096)
    reader = SnapshotReader(writer.name)
    try:
        assert reader.read() is None and reader.count == 0
        first = (0.01, 1, {"a": (1.5, 0, 0.01), "arr": ([1.0, 2.0], 1, 0.0), "s": ("x", 0, 0.0)})
        assert writer.publish(first)
        got = reader.read()
        assert got == first
        assert reader.read() is got  # same count: the decoded copy is reused
        second = (0.02, 2, {"a": (2.5, 0, 0.02)})
        writer.publish(second)
        writer.publish((0.03, 3, {"a": (3.5, 0, 0.03)}))
        assert reader.read() == (0.03, 3, {"a": (3.5, 0, 0.03)}) and reader.count == 3
        # Too large for a slot: counted and skipped, the last good one stays readable.
        assert not writer.publish((0.04, 4, {"big": ("x" * 8000, 0, 0.0)}))
        assert writer.too_large == 1 and reader.read()[1] == 3
    finally:
        reader.close()
        writer.close()
    assert not writer.publish(first)  # closed: skipped, never raised on the cycle
    with pytest.raises(PlcError, match="has gone"):
        SnapshotReader(writer.name)


def test_snapshot_reader_retries_a_slot_being_written_then_gives_up() -> None:
    writer = SnapshotWriter(capacity=1024)
    reader = SnapshotReader(writer.name)
    try:
        writer.publish((0.0, 1, {}))
        # The writer "inside" the latest slot (odd sequence): a reader must not use it.
        shm_buf = writer._buf
        assert shm_buf is not None
        base = HEADER_BYTES + (1 % 2) * (16 + writer.capacity)
        (seq,) = struct.unpack_from("<Q", shm_buf, base)
        struct.pack_into("<Q", shm_buf, base, seq + 1)
        with pytest.raises(PlcError, match="overtaken"):
            reader.read()
        assert reader.retries > 0
        struct.pack_into("<Q", shm_buf, base, seq)
        assert reader.read() == (0.0, 1, {})
    finally:
        reader.close()
        writer.close()


# -- the protocol -------------------------------------------------------------------


def test_requests_are_json_and_checked() -> None:
    raw = encode_request(7, Op.WRITE, "x.y", [1, 2])
    assert json.loads(raw) == {"id": 7, "op": "write", "name": "x.y", "value": [1, 2]}
    assert decode_request(raw) == (7, Op.WRITE, "x.y", [1, 2])
    assert decode_request(encode_request(1, Op.STATUS)) == (1, Op.STATUS, None, None)
    with pytest.raises(ValueError):
        encode_request(1, Op.WRITE, "x", float("nan"))
    for bad in (b"\x80\x04pickle", b"[]", b'{"id": 1, "op": "exec"}', b'{"op": "status"}',
                b'{"id": 1, "op": "write", "name": 3}', b'{"id": true, "op": "status"}',
                b'{"id": 1, "op": "status", "x": NaN}'):
        with pytest.raises(ProtocolError):
            decode_request(bad)


@pytest.mark.parametrize("error", [BindingError("no x"), PermissionError("read-only"),
                                   ValueError("too big"), StateError("not now"),
                                   KeyError("k")])
def test_answers_keep_the_exception_class(error: Exception) -> None:
    raw = encode_answer(5, error=error)
    assert answer_id(raw) == 5
    with pytest.raises(type(error)) as caught:
        decode_answer(raw)
    assert str(caught.value).strip("'") == str(error).strip("'")


def test_foreign_exceptions_become_plc_errors_and_results_pass() -> None:
    with pytest.raises(PlcError, match="boom") as caught:
        decode_answer(encode_answer(1, error=RuntimeError("boom")))
    assert type(caught.value) is PlcError
    assert decode_answer(encode_answer(2, {"a": 1})) == (2, {"a": 1})
    with pytest.raises(ProtocolError):
        decode_answer(pickle.dumps("nonsense"))


def test_proxy_has_the_plc_view_signatures() -> None:
    assert isinstance(PlcViewProxy.__new__(PlcViewProxy), PlcView)
    for name, proto in inspect.getmembers(PlcView, inspect.isfunction):
        if name.startswith("_"):
            continue
        want = list(inspect.signature(proto).parameters)
        assert list(inspect.signature(getattr(PlcViewProxy, name)).parameters) == want, name


def test_proxy_request_timeout_is_a_plc_error() -> None:
    writer = SnapshotWriter(capacity=1024)
    mine, theirs = Pipe()
    proxy = PlcViewProxy(SnapshotReader(writer.name), mine, timeout_s=0.05)
    try:
        with pytest.raises(PlcError, match="did not answer status"):
            proxy.status()
        assert json.loads(theirs.recv_bytes())["op"] == "status"
        assert proxy.snapshot() == (0.0, 0, {})
    finally:
        proxy.close()
        theirs.close()
        writer.close()


# -- the HMI process ----------------------------------------------------------------


@pytest.fixture
def plc() -> DemoPlc:
    plc = DemoPlc(seed=3)
    plc.advance(2)
    return plc


@pytest.fixture
def host(plc: DemoPlc) -> Iterator[CommProcessHost]:
    spec = ServerSpec("hmi", "hmi.web.server:HmiServer",
                      {"layout": DEMO_LAYOUT, "port": 0, "token": TOKEN, "stream_hz": 20.0})
    host = CommProcessHost(plc, [spec], name="hmi", restart_delay_s=0.1)
    host.start()
    try:
        yield host
    finally:
        host.stop()
    assert plc._sinks == []  # the snapshot sink left with the host


def _url(host: CommProcessHost) -> str:
    return str(host.info["hmi"]["url"])


def test_hmi_process_serves_snapshots_from_shared_memory(host: CommProcessHost,
                                                         plc: DemoPlc) -> None:
    assert host.pid is not None and host.pid != os.getpid()
    code, status = _request(_url(host) + "api/status")
    assert code == 200 and status["cycles"] == 2
    plc.advance(3)
    writer = host.snapshot_writer
    assert writer is not None and writer.published >= 2
    code, row = _request(_url(host) + "api/variables/axis.ee_x_mm")
    assert code == 200
    assert row["axis.ee_x_mm"]["value"] == plc.snapshot()[2]["axis.ee_x_mm"][0]
    assert row["axis.ee_x_mm"]["timestamp_s"] == pytest.approx(0.05)


def test_hmi_process_commands_and_writes_keep_their_status_codes(host: CommProcessHost,
                                                                 plc: DemoPlc) -> None:
    url = _url(host)
    assert _request(url + "api/command", {"command": "stop"})[0] == 401
    assert _request(url + "api/command", {"command": "stop"}, "wrong")[0] == 403
    code, body = _request(url + "api/command", {"command": "stop"}, TOKEN)
    assert code == 200, body
    plc.advance()
    assert plc.state.value == "STOP"
    code, body = _request(url + "api/command", {"command": "stop"}, TOKEN)
    assert code == 409 and "STOP" in body["error"]
    path = url + "api/variables/lowpass.cutoff_hz"
    code, body = _request(path, {"value": 500}, TOKEN)
    assert code == 400 and "[0.1, 50.0]" in body["error"]
    assert _request(url + "api/variables/lm.x_mm", {"value": 1}, TOKEN)[0] == 403
    assert _request(url + "api/variables/ghost", {"value": 1}, TOKEN)[0] == 404
    assert _request(path, {"value": 12.5}, TOKEN)[0] == 200
    plc.advance()
    assert ("lowpass.cutoff_hz", 12.5) in plc.applied
    assert _request(path)[1]["lowpass.cutoff_hz"]["value"] == 12.5


def test_killed_hmi_process_is_a_warning_and_comes_back_on_the_same_port(
        host: CommProcessHost, plc: DemoPlc) -> None:
    url, first_pid = _url(host), host.pid
    assert first_pid is not None
    os.kill(first_pid, signal.SIGKILL)
    _wait_for("the restart", lambda: host.restarts == 1 and host.pid not in (None, first_pid))
    faults = [f for f in plc.status()["faults"] if f["source"] == "hmi"]
    assert [(f["code"], f["severity"]) for f in faults] == [("comm_process_died", "WARNING")]
    assert plc.state.value == "RUN"
    assert _url(host) == url
    code, status = _request(url + "api/status")
    assert code == 200 and status["plc_state"] == "RUN"


def test_port_in_use_fails_the_start_with_the_servers_message(host: CommProcessHost,
                                                              plc: DemoPlc) -> None:
    port = int(host.info["hmi"]["port"])
    spec = ServerSpec("hmi", "hmi.web.server:HmiServer", {"port": port, "token": TOKEN})
    other = CommProcessHost(plc, [spec], name="hmi2")
    with pytest.raises(PlcError, match="cannot listen"):
        other.start()
    other.stop()
    assert other.snapshot_writer is None
    assert len(plc._sinks) == 1  # only the running host's


def test_bad_factory_fails_the_start() -> None:
    plc = DemoPlc()
    other = CommProcessHost(plc, [ServerSpec("x", "hmi.no_such_module:Server")], name="x")
    with pytest.raises(PlcError, match="cannot load the server factory"):
        other.start()
    other.stop()


def test_plc_run_serves_the_hmi_from_its_own_process(
        capsys: pytest.CaptureFixture[str]) -> None:
    from pathlib import Path

    from tools.cli import main

    demo = Path(__file__).resolve().parents[1] / "io_config" / "demo_standard_blocks.yaml"
    code = main(["run", str(demo), "--virtual-time", "--duration", "0.5",
                 "--hmi", "127.0.0.1:0", "--hmi-token", TOKEN, "--quiet"])
    assert code == 0
    err = capsys.readouterr().err
    assert f"#token={TOKEN}" in err and "plc: HMI at http://127.0.0.1:" in err
    assert "WARNING" not in err  # loopback: no exposure warning
