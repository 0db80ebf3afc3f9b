"""The HMI on the real PLC: the capsule project on the simulated machine, virtual clock.

One PLC runs for the whole module in a background thread (``plc.run()`` until
``request_stop()``); the HMI server serves it on a free port from its own process, as
``plc run`` starts it (:mod:`hmi.comm.host`). The HTTP checks use
``urllib`` (no extra threads); the browser check uses Debian's Chromium through
Playwright and is skipped without it. Waits are bounded waits for a state to appear,
never timing assertions.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import threading
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np
import pytest
from machine_rig import cycling_machine
from waiting import wait_for

from hmi.comm.host import CommProcessHost
from hmi.comm.server_spec import ServerSpec
from hmi.plc_view import PlcView
from hmi.web.json_codec import to_json
from runtime.plc import Plc, PlcState
from tools.compliance.chromium import CHROMIUM, launch_chromium
from tools.run.project_loading import load

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ROOT / "io_config" / "capsule_tracking.yaml"
TOKEN = "real-plc-test-token"
WAIT_S = 15.0
WAIT_MS = int(WAIT_S * 1e3)

# Playwright's sync driver keeps an asyncio executor thread until its browser closes.
pytestmark = pytest.mark.foreign_threads("asyncio_")


def as_view(plc: Plc) -> PlcView:
    """Static check: mypy rejects this line if ``Plc`` does not satisfy ``PlcView``."""
    return plc


@dataclass
class Rig:
    plc: Plc
    server: CommProcessHost
    thread: threading.Thread
    devices: str  # "in_process" or "processes"

    @property
    def url(self) -> str:
        return str(self.server.info["hmi"]["url"])


def _strict_loads(text: str) -> Any:
    """``json.loads`` that refuses NaN and Infinity, as a browser's JSON.parse does."""

    def refuse(constant: str) -> Any:
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def _request(
    url: str, body: dict[str, Any] | None = None, token: str | None = None
) -> tuple[int, Any]:
    """GET (no body) or POST (JSON body); returns (HTTP status, decoded JSON answer)."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method="GET" if body is None else "POST")
    if data is not None:
        req.add_header("Content-Type", "application/json")
    if token is not None:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, _strict_loads(resp.read().decode())
    except urllib.error.HTTPError as err:
        with err:
            return err.code, _strict_loads(err.read().decode())


def _wait_for(what: str, condition: Callable[[], bool]) -> None:
    wait_for(what, condition, WAIT_S)


@pytest.fixture(scope="module", params=["in_process", "processes"])
def rig(request: pytest.FixtureRequest) -> Iterator[Rig]:
    """The machine with its simulated devices in the PLC's process, then in their own."""
    # The watchdog times real execution even on the virtual clock; on a loaded test host
    # (a browser beside the PLC, on two cores) a slow cycle must neither put the machine
    # into ERROR nor fill the fault list of the README's screenshot.
    project = load(str(PROJECT), ["plc.watchdog_reaction=warn", "tasks.capsule.watchdog_ms=250",
                                  f"simulation.devices={request.param}"])
    with cycling_machine(project, "intestine") as (plc, thread):
        server = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer", {
            "layout": project.section("hmi"), "port": 0, "token": TOKEN, "stream_hz": 20.0})],
            name="hmi")
        server.start()
        try:
            _wait_for("the first snapshot", lambda: plc.snapshot()[1] > 0)
            yield Rig(plc, server, thread, request.param)
        finally:
            server.stop()


def _faults(rig: Rig) -> list[str]:
    """The PLC's faults, for failure messages."""
    return [f"{f.source} {f.code}: {f.message}" for f in rig.plc.faults]


def _state(rig: Rig) -> PlcState:
    """The PLC's state now (a call, so that type checkers do not narrow it)."""
    return rig.plc.state


def _cycles(rig: Rig) -> int:
    return int(_request(rig.url + "api/status")[1]["cycles"])


def test_real_plc_satisfies_the_plc_view(rig: Rig) -> None:
    plc = rig.plc
    assert isinstance(plc, PlcView)
    view = as_view(plc)
    for name, proto in inspect.getmembers(PlcView, inspect.isfunction):
        if name.startswith("_"):
            continue
        impl = getattr(type(plc), name)
        want = [p.name for p in inspect.signature(proto).parameters.values()]
        got = [p.name for p in inspect.signature(impl).parameters.values()]
        assert got[: len(want)] == want, f"{name}: {got} vs the protocol's {want}"
        assert all(
            p.default is not inspect.Parameter.empty
            for p in list(inspect.signature(impl).parameters.values())[len(want) :]
        ), f"{name} has extra required parameters"
        assert get_type_hints(impl)["return"] == get_type_hints(proto)["return"], name
    # Real calls, shapes as the protocol documents them.
    status = view.status()
    assert status["plc_state"] in ("RUN", "STOP", "ERROR")
    assert isinstance(status["time_s"], float) and isinstance(status["cycles"], int)
    task = status["tasks"]["capsule"]
    for key in ("interval_ms", "cycles", "overruns", "watchdog_trips"):
        assert key in task
    for key in ("last", "min", "mean", "max", "p50", "p99"):
        assert key in task["exec_ms"] and key in task["lateness_ms"]
    assert len(task["histogram"]["edges_ms"]) == len(task["histogram"]["counts"]) + 1
    for device in status["devices"].values():
        assert {"kind", "quality", "stats"} <= set(device)
    time_s, cycle, values = view.snapshot()
    assert isinstance(time_s, float) and isinstance(cycle, int)
    value, quality, stamp = values["pose.x_mm"]
    assert isinstance(value, float) and quality in (0, 1, 2) and isinstance(stamp, float)
    info = view.variable_info()
    for name in ("pose.x_mm", "sensors.bz_mT", "tracker.deadband_mm"):
        assert {"type", "shape", "area", "unit", "writable", "min", "max"} <= set(info[name])
    assert info["sensors.bz_mT"]["shape"] == [25]
    assert info["tracker.deadband_mm"]["writable"] is True
    with pytest.raises(ValueError):
        view.command("jump")
    with pytest.raises(ValueError):
        view.write_variable("tracker.deadband_mm", -1.0)
    with pytest.raises(PermissionError):
        view.write_variable("pose.x_mm", 1.0)
    from runtime.errors import BindingError

    with pytest.raises(BindingError):
        view.write_variable("no.such_variable", 1.0)


def test_status_and_snapshot_encode_as_browser_json(rig: Rig) -> None:
    _wait_for("a few cycles", lambda: rig.plc.status()["cycles"] > 20)
    status = rig.plc.status()
    snapshot = rig.plc.snapshot()
    decoded = _strict_loads(to_json(status))
    assert decoded["plc_state"] == status["plc_state"]
    time_s, cycle, values = _strict_loads(to_json(snapshot))
    assert cycle == snapshot[1] and set(values) == set(snapshot[2])
    assert len(values["sensors.bz_mT"][0]) == 25
    # What a diverging estimator or a NumPy-typed block would hand over.
    tampered: dict[str, tuple[Any, Any, Any]] = dict(snapshot[2])
    tampered["pose.x_mm"] = (math.nan, 2, time_s)
    tampered["pose.y_mm"] = (np.float32(1.5), np.int64(0), np.float64(time_s))
    tampered["sensors.bz_mT"] = (np.array([np.inf, -np.inf, 1.0]), 0, time_s)
    tampered["state"] = (PlcState.RUN, 0, time_s)
    _, _, out = _strict_loads(to_json((time_s, cycle, tampered)))
    assert out["pose.x_mm"] == [None, 2, time_s]
    assert out["pose.y_mm"] == [1.5, 0, time_s]
    assert out["sensors.bz_mT"][0] == [None, None, 1.0]
    assert out["state"][0] == "RUN"


def test_http_status_and_variables(rig: Rig) -> None:
    code, status = _request(rig.url + "api/status")
    assert code == 200 and status["plc_state"] == "RUN"
    first = status["cycles"]
    _wait_for("cycles to grow", lambda: _cycles(rig) > first)
    code, variables = _request(rig.url + "api/variables")
    assert code == 200
    for name in ("pose.x_mm", "pose.y_mm", "pose.z_mm", "tracking.magnet_x_mm", "axis.ee_x_mm"):
        row = variables[name]
        assert row["quality_name"] == "GOOD" and row["quality"] == 0, (name, row)
        assert isinstance(row["value"], float) and row["unit"] == "mm"
    assert len(variables["sensors.bz_mT"]["value"]) == 25
    assert variables["tracker.deadband_mm"]["area"] == "P"
    code, only = _request(rig.url + "api/variables?filter=pose.*_mm")
    assert code == 200 and "pose.x_mm" in only and "sensors.bz_mT" not in only
    code, layout = _request(rig.url + "api/layout")
    assert code == 200 and layout["missing"] == []


def test_http_commands_need_the_token_and_apply(rig: Rig) -> None:
    url = rig.url + "api/command"
    code, answer = _request(url, {"command": "stop"})
    assert code == 401, answer
    code, answer = _request(url, {"command": "stop"}, token="not-the-token")
    assert code == 403, answer
    assert _state(rig) is PlcState.RUN
    code, answer = _request(url, {"command": "stop"}, token=TOKEN)
    assert code == 200 and answer == {"ok": True, "command": "stop"}
    _wait_for("STOP", lambda: _request(rig.url + "api/status")[1]["plc_state"] == "STOP")
    # I/O keeps cycling in STOP; the logic does not.
    stopped_at = _cycles(rig)
    _wait_for("cycles in STOP", lambda: _cycles(rig) > stopped_at)
    # STOP latches the drives' safe state until an acknowledge (runtime semantics):
    # without "ack" the axis would time out enabling them and raise an ERROR.
    code, answer = _request(url, {"command": "ack"}, token=TOKEN)
    assert code == 200, answer
    code, answer = _request(url, {"command": "start"}, token=TOKEN)
    assert code == 200, answer
    _wait_for("RUN", lambda: _request(rig.url + "api/status")[1]["plc_state"] == "RUN")
    code, answer = _request(url, {"command": "jump"}, token=TOKEN)
    assert code == 400 and "unknown command" in answer["error"]


def test_http_parameter_write(rig: Rig) -> None:
    url = rig.url + "api/variables/tracker.deadband_mm"
    code, _ = _request(url, {"value": 5})
    assert code == 401
    code, answer = _request(url, {"value": 5}, token=TOKEN)
    assert code == 200, answer

    def applied(value: float) -> Callable[[], bool]:
        return lambda: rig.plc.snapshot()[2]["tracker.deadband_mm"][0] == value

    _wait_for("the new deadband", applied(5.0))
    tracker = next(b for b in rig.plc.blocks() if b.name == "tracker")
    assert tracker.deadband_mm == 5.0  # type: ignore[attr-defined]
    code, row = _request(url)
    assert code == 200 and row["tracker.deadband_mm"]["value"] == 5.0
    code, answer = _request(url, {"value": -1}, token=TOKEN)
    assert code == 400, answer
    assert "tracker.deadband_mm" in answer["error"]
    code, answer = _request(url, {"value": "wide"}, token=TOKEN)
    assert code == 400, answer
    code, answer = _request(rig.url + "api/variables/pose.x_mm", {"value": 1.0}, token=TOKEN)
    assert code == 403, answer
    code, answer = _request(rig.url + "api/variables/no.such", {"value": 1.0}, token=TOKEN)
    assert code == 404, answer
    assert rig.plc.snapshot()[2]["tracker.deadband_mm"][0] == 5.0
    code, _ = _request(url, {"value": 3.0}, token=TOKEN)
    assert code == 200
    _wait_for("the deadband restored", applied(3.0))


# -- in a browser ------------------------------------------------------------------

_CANVAS_DRAWN = """(id) => {
    const c = document.getElementById(id);
    if (!c || !c.width) return false;
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) return true;
    return false;
}"""


@pytest.mark.skipif(not os.path.exists(CHROMIUM), reason=f"Chromium not found at {CHROMIUM}")
def test_browser_on_the_real_plc(rig: Rig, readme_picture: Callable[[str], Path],
                                 tmp_path: Path) -> None:
    # The README's picture is the in-process machine's, with its long trail; the run
    # with the devices in their own processes must not overwrite it.
    screenshot = (readme_picture("hmi-screenshot.png") if rig.devices == "in_process"
                  else tmp_path / "hmi-screenshot.png")
    assert _state(rig) is PlcState.RUN, _faults(rig)
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    expect = sync_api.expect
    errors: list[str] = []
    with sync_api.sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            context = browser.new_context(viewport={"width": 1600, "height": 1250})
            page = context.new_page()
            page.on("pageerror", lambda err: errors.append(str(err)))
            page.set_default_timeout(WAIT_MS)
            page.goto(rig.url + f"#token={TOKEN}")
            expect(page.locator("#title")).to_have_text("Capsule tracking")
            expect(page.locator("#conn")).to_have_text("live")
            expect(page.locator("#plc-state")).to_have_text("RUN")
            expect(page.locator("#token-state")).to_have_text("token set")
            expect(page.locator(".task[data-task=capsule]")).to_be_visible()
            row = page.locator('#var-body tr[data-name="pose.x_mm"]')
            expect(row).to_have_attribute("data-quality", "GOOD")

            # Live values: both views draw and their readouts move.
            tracking = page.locator("#tracking-readout")
            sensors = page.locator("#sensors-readout")
            expect(tracking).to_contain_text("est (")
            expect(tracking).to_contain_text("true (")
            expect(sensors).to_contain_text("peak |Bz|")
            page.wait_for_function(_CANVAS_DRAWN, arg="tracking-canvas")
            page.wait_for_function(_CANVAS_DRAWN, arg="sensors-canvas")
            before_t, before_s = tracking.inner_text(), sensors.inner_text()
            expect(tracking).not_to_have_text(before_t)
            expect(sensors).not_to_have_text(before_s)
            cycles = page.locator("#plc-cycles").inner_text()
            expect(page.locator("#plc-cycles")).not_to_have_text(cycles)

            # The README's picture: trails long enough to show the path's shape (50 s
            # of machine time: 30 s of the test's on a quiet host, minutes on a loaded
            # one), drawn only when the picture is written; else 2 s of trail.
            if rig.devices == "in_process":
                t0 = page.evaluate("() => window.hmi.timeS")
                writing = os.environ.get("PLC_UPDATE_README_PICTURES") == "1"
                least = "Math.max(t0 + 20, 50)" if writing else "t0 + 2"
                page.wait_for_function(f"(t0) => window.hmi.timeS > {least}", arg=t0,
                                       timeout=600_000 if writing else WAIT_MS)
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(screenshot), full_page=True)

            # Stop and start from the page reach the real PLC (ack releases the drives'
            # safe state latched by STOP, see the HTTP test).
            page.click("#cmd-stop")
            expect(page.locator("#message")).to_have_text("stop sent")
            expect(page.locator("#plc-state")).to_have_text("STOP")
            assert _state(rig) is PlcState.STOP
            page.click("#cmd-ack")
            expect(page.locator("#message")).to_have_text("ack sent")
            page.click("#cmd-start")
            expect(page.locator("#plc-state")).to_have_text("RUN")
            assert _state(rig) is PlcState.RUN, _faults(rig)
            context.close()
        finally:
            browser.close()
    assert not errors, f"script errors in the page: {errors}"
    assert screenshot.stat().st_size > 50_000
