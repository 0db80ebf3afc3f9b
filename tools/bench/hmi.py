"""How much a live HMI disturbs the capsule cycle, in real time.

The capsule project runs twice on the real clock with its simulated machine
(intestine path): once with no HMI, once with the HMI server and one page following
the live stream at the server's default rate. The page is a headless Chromium when
``/usr/bin/chromium`` and Playwright are there; otherwise an aiohttp WebSocket client
subscribes to ``/api/stream`` (it decodes each message, as a page would) and the result
says so. The first ``warmup_s`` of each run (boot, cold start of the estimator) are
not counted.

Example
-------
>>> from tools.bench.hmi import bench_hmi_disturbance
>>> result = bench_hmi_disturbance(duration_s=5.0)          # doctest: +SKIP
>>> result["difference"]["lateness_ms"]["p99"]              # doctest: +SKIP
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from tools.bench.window import KEYS, measure_window, simulated_plc
from tools.compliance.chromium import CHROMIUM, chromium_available, launch_chromium

CAPSULE = Path(__file__).resolve().parents[2] / "io_config" / "capsule_tracking.yaml"
PAGE_TIMEOUT_MS = 20_000


@contextlib.contextmanager
def _chromium_page(url: str) -> Iterator[Callable[[], int]]:
    """A headless Chromium showing ``url`` and live; yields a reader of its message count."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = browser.new_page(viewport={"width": 1600, "height": 1250})
            page.goto(url)
            page.wait_for_function("() => window.hmi && window.hmi.messages > 0",
                                   timeout=PAGE_TIMEOUT_MS)
            yield lambda: int(page.evaluate("() => window.hmi.messages"))
        finally:
            browser.close()


@contextlib.contextmanager
def _websocket_client(url: str) -> Iterator[Callable[[], int]]:
    """An aiohttp client on ``/api/stream`` in its own thread; yields its message count."""
    import aiohttp

    received = [0]
    connected = threading.Event()
    loop = asyncio.new_event_loop()
    sockets: list[aiohttp.ClientWebSocketResponse] = []
    errors: list[BaseException] = []

    async def follow() -> None:
        async with aiohttp.ClientSession() as session, session.ws_connect(url) as ws:
            sockets.append(ws)
            connected.set()
            async for msg in ws:
                if msg.type != aiohttp.WSMsgType.TEXT:
                    break
                json.loads(msg.data)  # what a page does with each message
                received[0] += 1

    def body() -> None:
        try:
            loop.run_until_complete(follow())
        except Exception as err:  # reported by the caller
            errors.append(err)
        finally:
            connected.set()
            loop.close()

    thread = threading.Thread(target=body, name="bench-hmi-ws", daemon=True)
    thread.start()
    try:
        if not connected.wait(PAGE_TIMEOUT_MS / 1e3) or not sockets:
            raise RuntimeError(f"the stream client did not connect to {url}: {errors!r}")
        yield lambda: received[0]
    finally:
        if sockets and thread.is_alive():
            with contextlib.suppress(Exception):
                asyncio.run_coroutine_threadsafe(sockets[0].close(), loop).result(5.0)
        thread.join(10.0)


def _run_once(duration_s: float, warmup_s: float, scenario: str, with_hmi: bool,
              use_browser: bool, config: Path, overrides: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        project, plc = stack.enter_context(simulated_plc(str(config), overrides, scenario))
        messages: Callable[[], int] | None = None
        if with_hmi:
            from hmi.comm.host import CommProcessHost
            from hmi.comm.server_spec import ServerSpec
            from hmi.web.auth import resolve_token

            # In its own process, as ``plc run`` starts it.
            token = resolve_token(None)
            server = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer", {
                "layout": project.section("hmi"), "port": 0, "token": token})], name="hmi")
            url = str(server.start()["hmi"]["url"])
            stack.callback(server.stop)
            client = (_chromium_page(f"{url}#token={token}") if use_browser
                      else _websocket_client(f"{url}api/stream"))
            messages = stack.enter_context(client)
        # Opened only now: an opened PLC that does not cycle while the browser starts
        # would starve the drives of SYNC and make them fault before the first cycle.
        plc.open()
        at_window: list[int] = []
        out = measure_window(plc, warmup_s, duration_s,
                             None if messages is None else lambda: at_window.append(messages()))
        if messages is not None:
            out["stream_messages"] = messages() - (at_window[0] if at_window else 0)
            from hmi.web.server import DEFAULT_STREAM_HZ

            out["stream_hz"] = DEFAULT_STREAM_HZ
    return out


WATCHDOG_WARN = "plc.watchdog_reaction=warn"
"""Default override: a tripped watchdog is counted, not a reason to stop the logic (in
the safe state the blocks stop running and the exec times would compare nothing)."""


def bench_hmi_disturbance(duration_s: float = 5.0, warmup_s: float = 1.0,
                          scenario: str = "intestine", config: Path = CAPSULE,
                          overrides: tuple[str, ...] = (WATCHDOG_WARN,)) -> dict[str, Any]:
    """Exec time and lateness of the capsule task without and with a live HMI page.

    Parameters
    ----------
    duration_s
        Real time counted per run (s), after ``warmup_s``.
    warmup_s
        Real time run first and not counted (s).
    scenario
        Scenario of the simulated machine.
    config
        Project file.
    overrides
        ``--set`` style overrides applied to both runs.

    Returns
    -------
    dict
        ``{"duration_s", "scenario", "client": "chromium"|"websocket", "client_note",
        "without_hmi": RUN, "with_hmi": RUN, "difference": {"exec_ms": {p50, p99, max},
        "lateness_ms": {...}}}`` where RUN is ``{"cycles", "exec_ms": {"p50", "p99",
        "max"}, "lateness_ms": {...}, "overruns", "watchdog_trips", "plc_state", "faults_in_warmup",
        "faults": {"source code SEVERITY": n}}`` (plus
        ``stream_messages`` and ``stream_hz`` with the HMI); times in ms, difference
        is with minus without.
    """
    use_browser = chromium_available()
    sets = list(overrides)
    without = _run_once(duration_s, warmup_s, scenario, False, use_browser, config, sets)
    with_hmi = _run_once(duration_s, warmup_s, scenario, True, use_browser, config, sets)
    return {
        "duration_s": duration_s,
        "warmup_s": warmup_s,
        "scenario": scenario,
        "overrides": sets,
        "client": "chromium" if use_browser else "websocket",
        "client_note": (
            "headless Chromium showing the HMI page" if use_browser else
            f"Chromium or Playwright missing ({CHROMIUM}): an aiohttp WebSocket client on "
            "/api/stream decoding each message stood in for the page"),
        "without_hmi": without,
        "with_hmi": with_hmi,
        "difference": {
            group: {k: round(with_hmi[group][k] - without[group][k], 3) for k in KEYS}
            for group in ("exec_ms", "lateness_ms")
        },
    }


if __name__ == "__main__":
    import logging

    # As in ``plc``: device trouble shows as PLC faults, not as vendor log lines.
    for _name in ("pymodbus", "can", "canopen"):
        logging.getLogger(_name).setLevel(logging.CRITICAL)
    print(json.dumps(bench_hmi_disturbance(), indent=2))
