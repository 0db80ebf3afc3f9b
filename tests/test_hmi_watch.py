"""Watching variables: the stream's watch list and ``plc watch`` (lines, rate, exits).

The command runs against an in-process HMI server of the synthetic PLC over loopback;
the lines and the rate limiting are also tested alone, on given times. Waits are
bounded waits for a state to appear, never timing assertions.
"""

from __future__ import annotations

import asyncio
import datetime as dt
import itertools
import json
import re
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
from hypothesis import given
from hypothesis import strategies as st
from waiting import wait_for

from hmi.web.server import HmiServer
from hmi.web.stream import MAX_WATCH_NAMES, parse_watch
from tools.cli import main
from tools.commands.watch import options_from, unknown_name_message, watch_command
from tools.commands.watch_lines import (
    ChangeThrottle,
    WatchSample,
    format_line,
    format_value,
    samples_of,
)
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

ROOT = Path(__file__).resolve().parents[1]
WAIT_S = 10.0
LINE = re.compile(r"^\d\d:\d\d:\d\d\.\d{3}Z +(?P<t>-?\d+\.\d{3}) s  (?P<name>\S+) +"
                  r"(?P<value>.+?)  (?P<quality>GOOD|STALE|BAD)(?P<forced>  FORCED)?$")


@pytest.fixture
def plc() -> DemoPlc:
    # Each stream tick advances the demo, so values change without a clock thread.
    return DemoPlc(seed=4, cycles_per_snapshot=3)


@pytest.fixture
def server(plc: DemoPlc) -> Iterator[HmiServer]:
    with HmiServer(plc, DEMO_LAYOUT, port=0, token="t", stream_hz=20.0) as srv:
        yield srv


# -- the stream's watch list ----------------------------------------------------------

async def _watch_over_stream(url: str, sent: list[str], wanted: str) -> list[dict[str, Any]]:
    """Send ``sent`` messages, then read until a non-full tick carries ``wanted``."""
    received: list[dict[str, Any]] = []
    async with (
        aiohttp.ClientSession() as session,
        session.ws_connect(url.replace("http", "ws") + "api/stream") as ws,
    ):
        for text in sent:
            await ws.send_str(text)
        while True:
            msg = await asyncio.wait_for(ws.receive(), timeout=WAIT_S)
            assert msg.type == aiohttp.WSMsgType.TEXT
            received.append(json.loads(msg.data))
            last = received[-1]
            if last["type"] == "update" and not last["full"] and wanted in last["values"]:
                return received


def test_a_watched_variable_rides_every_tick_until_the_client_leaves(
        server: HmiServer) -> None:
    assert "lm.iterations" not in server.layout.names()
    refusals = ["not json", json.dumps({"type": "watch", "names": "lm.iterations"}),
                json.dumps({"type": "watch", "names": ["x"] * (MAX_WATCH_NAMES + 1)})]
    received = asyncio.run(_watch_over_stream(
        server.url, [*refusals, json.dumps({"type": "watch",
                                            "names": ["lm.iterations", "no.such"]})],
        "lm.iterations"))
    errors = [m["error"] for m in received if m["type"] == "watch_refused"]
    assert len(errors) == 3 and "a list of variable names" in errors[1]
    assert f"{MAX_WATCH_NAMES} at most" in errors[2]
    last = received[-1]
    assert "no.such" not in last["values"]
    assert set(last["values"]) == {*server.layout.names(), "lm.iterations"}
    # The client is gone: its names leave the ticks.
    wait_for("the watched name to leave the ticks",
             lambda: server.stream.tick_names == server.layout.names(), WAIT_S)


def test_watch_messages_are_checked() -> None:
    assert parse_watch('{"type": "watch", "names": ["a", "b", "a"]}') == (
        frozenset({"a", "b"}), None)
    assert parse_watch('{"type": "watch", "names": []}') == (frozenset(), None)
    for text, needle in [("[1]", "expected {"), ('{"type": "w", "names": []}', "expected {"),
                         ('{"type": "watch", "names": [1]}', "list of variable names"),
                         ('{"type": "watch", "names": [""]}', "1 to 200"),
                         (json.dumps({"type": "watch", "names": ["x" * 201]}), "1 to 200"),
                         ("[" * 100_000, "JSON object")]:
        names, problem = parse_watch(text)
        assert names is None and problem is not None and needle in problem, text


# -- lines and rate, on given times ---------------------------------------------------

def _sample(value: Any, quality: int = 0, forced: bool = False, t: float = 1.0) -> WatchSample:
    return WatchSample(value, quality, forced, t)


def test_values_and_lines_are_formatted() -> None:
    assert format_value(True) == "TRUE" and format_value(False) == "FALSE"
    assert format_value(0.1) == "0.1" and format_value(42) == "42"
    assert format_value(float("inf")) == "inf" and format_value(None) == "null"
    assert format_value("it's") == "'it$'s'"
    assert format_value([1.5, True, "a"]) == "[1.5, TRUE, 'a']"
    wall = dt.datetime(2026, 12, 22, 9, 30, 1, 234567, tzinfo=dt.UTC)
    line = format_line(wall, "adc.ok", _sample(False, 2, True, 12.3456), name_width=10)
    assert line == "09:30:01.234Z      12.346 s  adc.ok      FALSE  BAD  FORCED"
    assert LINE.match(line)
    assert format_line(wall, "x", _sample(1.5, 1)).endswith("  x  1.5  STALE")


def test_the_throttle_prints_at_most_one_line_per_period_and_the_latest_change() -> None:
    throttle = ChangeThrottle(["a", "b"], rate_hz=2.0)
    first = throttle.observe(0.0, {"a": _sample(1), "b": _sample(True)})
    assert [(n, s.value) for n, s in first] == [("a", 1), ("b", True)]
    assert throttle.observe(0.1, {"a": _sample(2), "b": _sample(True)}) == []
    assert throttle.observe(0.2, {"a": _sample(3)}) == []
    # Half a second after a's last line: its latest change, once.
    assert [(n, s.value) for n, s in throttle.observe(0.5, {})] == [("a", 3)]
    assert throttle.observe(0.6, {"a": _sample(3)}) == []
    # A change back to what was printed is no change.
    assert throttle.observe(0.7, {"a": _sample(4)}) == []
    assert throttle.observe(0.8, {"a": _sample(3)}) == []
    assert throttle.observe(2.0, {"a": _sample(3)}) == []
    # Quality and forcing are changes too, and a change of b is printed at once.
    assert [n for n, _ in throttle.observe(2.1, {"a": _sample(3, quality=1),
                                                 "b": _sample(True, forced=True)})] == ["a", "b"]
    assert throttle.observe(2.2, {"b": _sample(False, forced=True)}) == []
    assert [(n, s.value) for n, s in throttle.flush(2.3)] == [("b", False)]
    assert throttle.flush(2.4) == []
    with pytest.raises(ValueError, match="rate"):
        ChangeThrottle(["a"], 0.0)


@given(st.floats(0.5, 50.0),
       st.lists(st.tuples(st.floats(0.0, 0.5), st.integers(0, 3)), min_size=1, max_size=60))
def test_throttle_spacing_and_last_value(rate_hz: float,
                                         steps: list[tuple[float, int]]) -> None:
    throttle = ChangeThrottle(["v"], rate_hz)
    now = 0.0
    printed: list[tuple[float, int]] = []
    for dt_s, value in steps:
        now += dt_s
        printed += [(now, s.value) for _, s in throttle.observe(now, {"v": _sample(value)})]
    printed += [(now, s.value) for _, s in throttle.flush(now)]
    times = [t for t, _ in printed[:-1]]
    assert all(b - a >= (1 / rate_hz) * (1 - 1e-3) for a, b in itertools.pairwise(times))
    # What is printed last is what the variable was last.
    assert printed[-1][1] == steps[-1][1]
    assert all(a[1] != b[1] for a, b in itertools.pairwise(printed))


def test_samples_of_a_message() -> None:
    message = {"type": "update", "time_s": 3.5, "status": {"forces": {"names": ["b"]}},
               "values": {"a": [1.0, 0, 3.4], "b": [True, 1, 3.5], "c": "bad"}}
    samples = samples_of(message, ["a", "b", "c", "d"])
    assert samples == {"a": WatchSample(1.0, 0, False, 3.5), "b": WatchSample(True, 1, True, 3.5)}
    assert samples_of({"type": "update"}, ["a"]) == {}


def test_command_line_is_checked() -> None:
    options = options_from(["a", "b", "a"], "http://127.0.0.1:1", None, None, "tok")
    assert options.names == ("a", "b") and options.url == "http://127.0.0.1:1/"
    assert options.rate_hz == 2.0 and options.token == "tok"
    message = unknown_name_message(["lm.xmm", "zzz"], ["lm.x_mm", "lm.y_mm", "axis.state"])
    assert message.startswith("plc watch: unknown variables 'lm.xmm' (close: lm.x_mm, lm.y_mm)")
    assert "'zzz' (none is close)" in message


# -- plc watch against the server -----------------------------------------------------

def test_plc_watch_prints_changes_at_most_at_the_rate(
        server: HmiServer, plc: DemoPlc, capsys: pytest.CaptureFixture[str]) -> None:
    plc.force("tracking.enable", False, "test")
    rate_hz, duration_s = 4.0, 1.0
    names = ["lm.x_mm", "lm.iterations", "axis.state", "tracking.enable"]
    assert main(["watch", *names, "--url", server.url, "--rate", str(rate_hz),
                 "--duration", str(duration_s)]) == 0
    out = capsys.readouterr().out.splitlines()
    parsed = [LINE.match(line) for line in out]
    assert all(parsed), out
    by_name: dict[str, list[re.Match[str]]] = {}
    for m in parsed:
        assert m is not None
        by_name.setdefault(m["name"], []).append(m)
    assert set(by_name) == set(names)
    # Each variable once at the start, then at most one line per period (the 20 Hz
    # stream changes lm.x_mm on every tick), plus the change held back at the end.
    for name, lines in by_name.items():
        assert len(lines) <= rate_hz * duration_s * (1 + 1e-3) + 2, (name, lines)
    assert by_name["axis.state"][0]["value"] == "'OPERATION_ENABLED'"
    enable = by_name["tracking.enable"]
    assert [(m["value"], m["forced"]) for m in enable] == [("FALSE", "  FORCED")]
    times = [float(m["t"]) for m in by_name["lm.x_mm"]]
    assert times == sorted(times)


def test_plc_watch_refusals(server: HmiServer, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["watch", "lm.x_mm", "lm.xmm", "--url", server.url]) == 2
    err = capsys.readouterr().err
    assert err == ("plc watch: unknown variable 'lm.xmm' (close: lm.x_mm, lm.z_mm, lm.y_mm): "
                   "GET /api/variables lists them all\n")
    # Port 9 (discard) on loopback: refused on any test host.
    assert main(["watch", "lm.x_mm", "--url", "http://127.0.0.1:9/"]) == 1
    err = capsys.readouterr().err
    assert err == ("plc watch: no PLC answers at http://127.0.0.1:9/ (Connection refused): "
                   "is plc run serving its HMI there (--url)?\n")
    for argv, needle in [(["--rate", "0"], "--rate in (0, 100]"),
                         (["--duration", "-1"], "--duration > 0"),
                         (["--url", "ftp://x"], "expected --url")]:
        assert main(["watch", "lm.x_mm", *argv]) == 2
        err = capsys.readouterr().err
        assert needle in err and err.count("\n") == 1


def test_plc_watch_ends_with_exit_1_when_the_hmi_closes_the_stream(
        plc: DemoPlc, capsys: pytest.CaptureFixture[str]) -> None:
    srv = HmiServer(plc, DEMO_LAYOUT, port=0, token="t", stream_hz=20.0)
    srv.start()
    first_line = threading.Event()
    stopper = threading.Thread(target=lambda: (first_line.wait(WAIT_S), srv.stop()))
    stopper.start()
    lines: list[str] = []

    def out(line: str) -> None:
        lines.append(line)
        first_line.set()

    try:
        code = watch_command(options_from(["lm.x_mm"], srv.url, 20.0, None, None), out)
    finally:
        first_line.set()
        stopper.join()
        srv.stop()
    assert code == 1 and lines
    assert "closed the live stream" in capsys.readouterr().err


def test_ctrl_c_ends_plc_watch_with_exit_0(server: HmiServer) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "tools.cli", "watch", "lm.x_mm", "--url", server.url],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    guard = threading.Timer(60.0, proc.kill)
    guard.start()
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert LINE.match(first.rstrip("\n")), first
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=WAIT_S)
    finally:
        guard.cancel()
        guard.join()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert all(LINE.match(line) for line in out.splitlines())
