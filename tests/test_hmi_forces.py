"""Forcing on the running capsule machine: the HTTP API, ``plc force`` and the page.

One PLC (virtual clock, simulated devices in its process) runs for the whole module;
the HMI serves it from its own process as ``plc run`` does, so every force travels
the page or the CLI -> HTTP -> communication process -> PLC process path. Waits are
bounded waits for a state to appear, never timing assertions.
"""

from __future__ import annotations

import json
import re
import threading
import urllib.error
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from machine_rig import cycling_machine
from waiting import wait_for

from hmi.comm.host import CommProcessHost, ServerSpec
from hmi.plc_view import ForceControl
from runtime.plc import Plc, PlcState
from tools.cli import main
from tools.commands.force import parse_value
from tools.compliance.chromium import CHROMIUM, launch_chromium
from tools.run.project_loading import load

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ROOT / "io_config" / "capsule_tracking.yaml"
TOKEN = "force-test-token"
WAIT_S = 15.0
WAIT_MS = int(WAIT_S * 1e3)
FORCED = re.compile(r"\bforced\b")

pytestmark = pytest.mark.foreign_threads("asyncio_")


@dataclass
class Rig:
    plc: Plc
    server: CommProcessHost
    thread: threading.Thread

    @property
    def url(self) -> str:
        return str(self.server.info["hmi"]["url"])


@pytest.fixture(scope="module")
def rig() -> Iterator[Rig]:
    project = load(str(PROJECT), ["plc.watchdog_reaction=warn",
                                  "tasks.capsule.watchdog_ms=250",
                                  "simulation.devices=in_process"])
    with cycling_machine(project, "static") as (plc, thread):
        server = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer", {
            "layout": project.section("hmi"), "port": 0, "token": TOKEN,
            "stream_hz": 20.0})], name="hmi")
        server.start()
        try:
            wait_for("the first snapshot", lambda: plc.snapshot()[1] > 0, WAIT_S)
            yield Rig(plc, server, thread)
        finally:
            server.stop()


@pytest.fixture(autouse=True)
def no_forces_left(rig: Rig) -> Iterator[None]:
    yield
    rig.plc.release_all_forces("test teardown")


def _request(url: str, body: dict[str, Any] | None = None,
             token: str | None = TOKEN) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method="GET" if body is None else "POST")
    if data is not None:
        req.add_header("Content-Type", "application/json")
    if token is not None:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read().decode())
    except urllib.error.HTTPError as err:
        with err:
            return err.code, json.loads(err.read().decode())


def _value(rig: Rig, name: str) -> Any:
    return rig.plc.snapshot()[2][name][0]


def test_the_plc_and_its_proxy_are_force_controls(rig: Rig) -> None:
    from hmi.comm.plc_proxy import PlcViewProxy

    assert isinstance(rig.plc, ForceControl)
    assert isinstance(PlcViewProxy.__new__(PlcViewProxy), ForceControl)


def test_force_through_the_api_reaches_the_blocks_and_status(rig: Rig) -> None:
    wait_for("every channel valid", lambda: _value(rig, "sensors.bad_channels") == 0, WAIT_S)
    saturated = [32767] * 25  # full scale: every channel out of range for the block
    status, answer = _request(rig.url + "api/forces", {"name": "adc.counts",
                                                       "value": saturated,
                                                       "user": "tester"})
    assert status == 200, answer
    assert answer["force"]["by"] == "hmi 127.0.0.1 (tester)"
    assert answer["force"]["point"] == "after_latch" and answer["force"]["area"] == "I"
    wait_for("the forced input in the image",
             lambda: _value(rig, "adc.counts") == saturated, WAIT_S)
    # The block downstream of the forced input reads it: every channel out of range.
    wait_for("the ADC block sees the forced counts",
             lambda: _value(rig, "sensors.bad_channels") == 25, WAIT_S)
    assert _value(rig, "sensors.ok") is False
    status, answer = _request(rig.url + "api/status")
    assert answer["forces"]["count"] == 1 and answer["forces"]["names"] == ["adc.counts"]
    status, answer = _request(rig.url + "api/forces")
    assert answer["count"] == 1 and answer["forces"][0]["value"] == saturated
    status, answer = _request(rig.url + "api/forces/release", {"name": "adc.counts"})
    assert status == 200 and answer["released"] == ["adc.counts"]
    wait_for("the device's counts again",
             lambda: _value(rig, "adc.counts") != saturated, WAIT_S)
    wait_for("no forces in the status",
             lambda: _request(rig.url + "api/status")[1]["forces"]["count"] == 0, WAIT_S)
    events = rig.plc.forces.events()
    assert [e.action.value for e in events[-2:]] == ["force", "release"]
    assert events[-2].by == "hmi 127.0.0.1 (tester)"
    _back_to_run(rig)


def _back_to_run(rig: Rig) -> None:
    """Acknowledge what the saturated channels raised and run again (the blocks then
    read the device's counts: every channel valid)."""
    if rig.plc.state is not PlcState.RUN:
        rig.plc.command("ack")
        wait_for("STOP after the acknowledge", lambda: rig.plc.state is PlcState.STOP, WAIT_S)
        rig.plc.command("start")
        wait_for("RUN again", lambda: rig.plc.state is PlcState.RUN, WAIT_S)
    wait_for("every channel valid again",
             lambda: _value(rig, "sensors.bad_channels") == 0, WAIT_S)


def test_api_refusals(rig: Rig) -> None:
    url = rig.url + "api/forces"
    assert _request(url, {"name": "adc.ok", "value": True}, token=None)[0] == 401
    assert _request(url, {"name": "adc.ok", "value": True}, token="wrong")[0] == 403
    status, answer = _request(url, {"name": "adc.ok", "value": 5})
    assert status == 400 and "cannot force adc.ok: expected a BOOL" in answer["error"]
    status, answer = _request(url, {"name": "no.such", "value": 1})
    assert status == 404 and "no.such" in answer["error"]
    status, answer = _request(url, {"name": "drives.winch1.target_position", "value": 0})
    assert status == 403 and "force: allowed" in answer["error"]
    status, answer = _request(url, {"name": "adc.ok"})
    assert status == 400
    status, answer = _request(url, {"name": "adc.ok", "value": True, "user": "x" * 65})
    assert status == 400 and "user" in answer["error"]
    status, answer = _request(rig.url + "api/forces/release", {"name": "adc.ok"})
    assert status == 409 and "adc.ok is not forced" in answer["error"]
    status, answer = _request(rig.url + "api/forces/release", {})
    assert status == 400
    assert rig.plc.force_list() == []


def test_plc_force_cli(rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["--url", rig.url, "--token", TOKEN]
    assert main(["force", "adc.values", "[" + ", ".join(["1.5"] * 25) + "]", *base]) == 0
    assert "forced adc.values = [1.5" in capsys.readouterr().out
    assert main(["force", "cmd.reset_track", "TRUE", *base]) == 0
    assert main(["force", "--list", *base]) == 0
    out = capsys.readouterr().out
    assert "adc.values = [1.5" in out and "cmd.reset_track = true" in out and "plc force" in out
    wait_for("the forced array", lambda: _value(rig, "adc.values")[0] == 1.5, WAIT_S)
    assert main(["force", "--release", "cmd.reset_track", *base]) == 0
    assert "released cmd.reset_track" in capsys.readouterr().out
    assert main(["force", "--release-all", *base]) == 0
    assert "released 1: adc.values" in capsys.readouterr().out
    assert rig.plc.force_list() == []


def test_plc_watch_shows_the_forced_flag_through_the_comm_process(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["force", "cmd.reset_track", "TRUE", "--url", rig.url, "--token", TOKEN]) == 0
    capsys.readouterr()
    assert main(["watch", "cmd.reset_track", "adc.ok", "--url", rig.url,
                 "--duration", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    # The stream joins the status (the force marks) and the values of the snapshot,
    # sampled apart: the mark may come one message before the value it marks.
    assert any(re.search(r"  cmd\.reset_track  TRUE  GOOD  FORCED$", line) for line in out), out
    assert any(re.search(r"  adc\.ok +TRUE  GOOD$", line) for line in out), out


@pytest.mark.parametrize(("argv", "code", "needle"), [
    (["force", "adc.ok", "5"], 2, "cannot force adc.ok: expected a BOOL"),
    (["force", "no.such", "1"], 2, "unknown variable 'no.such'"),
    (["force", "drives.winch1.enable", "true"], 2, "force: allowed"),
    (["force", "--release", "adc.ok"], 2, "adc.ok is not forced"),
    (["force", "adc.ok"], 2, "expected NAME VALUE"),
    (["force", "--list", "--release-all"], 2, "give one of"),
])
def test_plc_force_cli_refusals_are_one_line_exit_2(
        rig: Rig, capsys: pytest.CaptureFixture[str], argv: list[str], code: int,
        needle: str) -> None:
    assert main([*argv, "--url", rig.url, "--token", TOKEN]) == code
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_plc_force_cli_without_token_or_plc(rig: Rig, capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PLC_HMI_TOKEN", raising=False)
    assert main(["force", "adc.ok", "true", "--url", rig.url]) == 2
    assert "--token" in capsys.readouterr().err
    assert main(["force", "adc.ok", "true", "--url", rig.url, "--token", "wrong"]) == 2
    assert "wrong token" in capsys.readouterr().err
    # A port nobody listens on: the PLC's own HMI port after it is closed is not known
    # to be free, so port 9 (discard) on loopback, refused on any test host.
    assert main(["force", "--list", "--url", "http://127.0.0.1:9/"]) == 1
    err = capsys.readouterr().err
    assert "no PLC answers at http://127.0.0.1:9/" in err and err.count("\n") == 1
    assert main(["force", "--list", "--url", "ftp://x"]) == 2


def test_values_typed_on_the_command_line() -> None:
    assert parse_value("1.5") == 1.5 and parse_value("42") == 42
    assert parse_value("TRUE") is True and parse_value("false") is False
    assert parse_value("[1, 2]") == [1, 2]
    assert parse_value("hello") == "hello"
    assert parse_value("NaN") == "NaN"  # refused by the variable's check, not here


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium")
def test_browser_forces_a_variable_and_sees_the_banner(rig: Rig) -> None:
    from playwright.sync_api import expect, sync_playwright

    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            errors: list[str] = []
            page.on("pageerror", lambda err: errors.append(str(err)))
            page.set_default_timeout(WAIT_MS)
            page.goto(rig.url + f"#token={TOKEN}")
            expect(page.locator("#conn")).to_have_text("live")
            expect(page.locator("#force-banner")).to_be_hidden()
            page.fill("#force-name", "cmd.reset_track")
            page.fill("#force-value", "true")
            page.click("#force-set")
            expect(page.locator("#message")).to_have_text("cmd.reset_track forced to TRUE")
            expect(page.locator("#force-banner")).to_be_visible()
            expect(page.locator("#force-banner-text")).to_have_text(
                "1 variable forced: cmd.reset_track")
            row = page.locator('#var-body tr[data-name="cmd.reset_track"]')
            expect(row).to_have_class(FORCED)
            entry = page.locator('#force-list [data-force="cmd.reset_track"]')
            expect(entry).to_contain_text("TRUE")
            expect(entry).to_contain_text("by hmi 127.0.0.1")
            assert [f["name"] for f in rig.plc.force_list()] == ["cmd.reset_track"]
            # A refusal is shown, nothing is forced.
            page.fill("#force-name", "drives.winch1.target_position")
            page.fill("#force-value", "0")
            page.click("#force-set")
            expect(page.locator("#message")).to_contain_text("force: allowed")
            page.click('[data-release="cmd.reset_track"]')
            expect(page.locator("#message")).to_have_text("cmd.reset_track released")
            expect(page.locator("#force-banner")).to_be_hidden()
            expect(row).not_to_have_class(FORCED)
            assert not errors, errors
        finally:
            browser.close()
