"""The HMI page in a real browser (Debian's Chromium, driven by Playwright).

Waits are bounded waits for a state to appear, never timing assertions.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from hmi.web.server import HmiServer
from tools.compliance.chromium import CHROMIUM
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "browser-test-token"
WAIT_MS = 10_000

if not os.path.exists(CHROMIUM):
    pytest.skip(f"Chromium not found at {CHROMIUM} (CI installs it)", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
expect = sync_api.expect
# playwright's sync driver keeps an asyncio executor thread until the module's browser
# fixture closes, after the last test's own check.
pytestmark = [pytest.mark.foreign_threads("asyncio_"),
              pytest.mark.usefixtures("no_leaked_hmi_threads")]


@pytest.fixture
def plc() -> DemoPlc:
    # Each stream tick advances the demo, so the page sees live values without a clock.
    return DemoPlc(seed=5, cycles_per_snapshot=3)


@pytest.fixture
def server(plc: DemoPlc) -> Iterator[HmiServer]:
    with HmiServer(plc, DEMO_LAYOUT, port=0, token=TOKEN, stream_hz=20.0) as srv:
        yield srv


@pytest.fixture
def page(browser: Any) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1600, "height": 1250})
    errors: list[str] = []
    pg = context.new_page()
    pg.on("pageerror", lambda err: errors.append(str(err)))
    pg.set_default_timeout(WAIT_MS)
    try:
        yield pg
    finally:
        context.close()
    assert not errors, f"script errors in the page: {errors}"


def enter_token(page: Any, token: str) -> None:
    page.fill("#token-input", token)
    page.click("#token-save")
    expect(page.locator("#token-state")).to_have_text("token set")


def test_page_loads_and_live_values_change(page: Any, server: HmiServer) -> None:
    page.goto(server.url)
    expect(page.locator("#title")).to_have_text("Capsule tracking (demo)")
    expect(page.locator("#conn")).to_have_text("live")
    expect(page.locator("#plc-state")).to_have_text("RUN")
    expect(page.locator("#var-body tr")).to_have_count(len(server.layout.names()) + 3)
    first = page.locator("#plc-cycles").inner_text()
    cell = page.locator('#var-body tr[data-name="lm.x_mm"] td.value')
    value = cell.inner_text()
    expect(page.locator("#plc-cycles")).not_to_have_text(first)
    expect(cell).not_to_have_text(value)
    expect(page.locator('#var-body tr[data-name="lm.x_mm"]')).to_have_attribute(
        "data-quality", "GOOD"
    )
    expect(page.locator(".task[data-task=capsule]")).to_be_visible()
    # The tracking canvas has drawn something other than the background.
    page.wait_for_function(
        """() => {
            const c = document.getElementById('tracking-canvas');
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
            for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) return true;
            return false;
        }"""
    )
    expect(page.locator("#sensors-readout")).to_contain_text("rms(measured")


def test_variable_filter_hides_rows(page: Any, server: HmiServer) -> None:
    page.goto(server.url)
    expect(page.locator("#conn")).to_have_text("live")
    page.fill("#var-filter", "lm.")
    visible = page.locator("#var-body tr:not(.hidden)")
    expect(visible).to_have_count(5)
    page.fill("#var-filter", "*_mT")
    expect(visible).to_have_count(2)
    expect(page.locator("#var-count")).to_have_text(re.compile(r"^2 of \d+$"))


def test_stop_and_start_round_trip(page: Any, server: HmiServer, plc: DemoPlc) -> None:
    page.goto(server.url)
    expect(page.locator("#plc-state")).to_have_text("RUN")
    enter_token(page, TOKEN)
    page.click("#cmd-stop")
    expect(page.locator("#message")).to_have_text("stop sent")
    expect(page.locator("#plc-state")).to_have_text("STOP")
    expect(page.locator("#plc-state")).to_have_class(re.compile("state-STOP"))
    assert plc.status()["plc_state"] == "STOP"
    page.click("#cmd-stop")
    expect(page.locator("#message")).to_contain_text("refused (409)")
    page.click("#cmd-start")
    expect(page.locator("#plc-state")).to_have_text("RUN")
    assert ("command", "stop") in plc.applied and plc.applied[-1] == ("command", "start")


def test_write_without_token_is_refused_and_shown(
    page: Any, server: HmiServer, plc: DemoPlc
) -> None:
    page.goto(server.url)
    expect(page.locator("#token-state")).to_have_text("no token")
    row = page.locator('.param[data-param="lowpass.cutoff_hz"]')
    row.locator("input").fill("12")
    row.locator("button").click()
    expect(page.locator("#message")).to_contain_text("refused (401)")
    expect(page.locator("#message")).to_have_class(re.compile("error"))
    enter_token(page, "not-the-token")
    row.locator("button").click()
    expect(page.locator("#message")).to_contain_text("refused (403)")
    assert not any(name == "lowpass.cutoff_hz" for name, _ in plc.applied)


def test_write_with_token_checks_limits_and_applies(
    page: Any, server: HmiServer, plc: DemoPlc
) -> None:
    page.goto(server.url + f"#token={TOKEN}")
    expect(page.locator("#token-state")).to_have_text("token set")
    assert "token" not in page.url
    row = page.locator('.param[data-param="lowpass.cutoff_hz"]')
    row.locator("input").fill("99")
    row.locator("button").click()
    expect(page.locator("#message")).to_contain_text("outside")
    row.locator("input").fill("12.5")
    row.locator("button").click()
    expect(page.locator("#message")).to_contain_text("written")
    expect(row.locator(".current")).to_have_text("12.500")
    assert ("lowpass.cutoff_hz", 12.5) in plc.applied


def test_fault_is_listed_and_acknowledged(page: Any, server: HmiServer, plc: DemoPlc) -> None:
    plc.raise_fault("winch2", "heartbeat_lost", "no heartbeat for 300 ms")
    page.goto(server.url + f"#token={TOKEN}")
    expect(page.locator("#plc-state")).to_have_text("ERROR")
    fault_row = page.locator("#faults-body tr").first
    expect(fault_row).to_contain_text("heartbeat_lost")
    expect(fault_row).to_contain_text("no")
    page.click("#faults-ack")
    expect(page.locator("#plc-state")).to_have_text("STOP")
    expect(fault_row.locator("td").last).to_have_text("yes")


def test_missing_views_degrade_gracefully(page: Any, plc: DemoPlc) -> None:
    layout = {"trends": ["lm.x_mm", "ghost.var"], "parameters": ["ghost.param"]}
    with HmiServer(plc, layout, port=0, token=TOKEN, stream_hz=20.0) as srv:
        page.goto(srv.url)
        expect(page.locator("#conn")).to_have_text("live")
        expect(page.locator("#tracking")).to_be_hidden()
        expect(page.locator("#sensors")).to_be_hidden()
        expect(page.locator("#trends")).to_be_visible()
        expect(page.locator('#trends-legend [data-trend="ghost.var"]')).to_contain_text("not bound")
        expect(page.locator('.param[data-param="ghost.param"]')).to_contain_text("not bound")
        expect(page.locator('#var-body tr[data-name="lm.x_mm"]')).to_be_visible()


def test_screenshot_for_the_readme(browser: Any,
                                   readme_picture: Callable[[str], Path]) -> None:
    screenshot = readme_picture("hmi-demo-screenshot.png")
    plc = DemoPlc(seed=7, cycles_per_snapshot=25)
    plc.advance(500)
    plc.raise_fault("winch3", "EMCY 0x8611", "following error above 2 mm", severity="WARNING")
    context = browser.new_context(viewport={"width": 1600, "height": 1250})
    try:
        with HmiServer(plc, DEMO_LAYOUT, port=0, token=TOKEN, stream_hz=20.0) as srv:
            pg = context.new_page()
            pg.goto(srv.url + f"#token={TOKEN}")
            expect(pg.locator("#conn")).to_have_text("live", timeout=WAIT_MS)
            # Enough stream ticks for trails and trends to show a shape.
            pg.wait_for_function("() => window.hmi.messages > 60", timeout=WAIT_MS * 2)
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            pg.screenshot(path=str(screenshot), full_page=True)
    finally:
        context.close()
    assert screenshot.stat().st_size > 20_000
