"""The HMI's watch window in a real browser (Debian's Chromium, driven by Playwright).

Waits are bounded waits for a state to appear, never timing assertions.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import pytest

from hmi.web.server import HmiServer
from tools.compliance.chromium import CHROMIUM
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

TOKEN = "watch-browser-token"
WAIT_MS = 10_000

if not os.path.exists(CHROMIUM):
    pytest.skip(f"Chromium not found at {CHROMIUM} (CI installs it)", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
expect = sync_api.expect
pytestmark = [pytest.mark.foreign_threads("asyncio_"),
              pytest.mark.usefixtures("no_leaked_hmi_threads")]

SPARK_DRAWN = """(name) => {
    const c = document.querySelector(`#watch-body tr[data-watch="${name}"] canvas.spark`);
    if (!c || Number(c.dataset.points) < 3) return false;
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) return true;
    return false;
}"""


@pytest.fixture
def plc() -> DemoPlc:
    # Each stream tick advances the demo, so the page sees live values without a clock.
    return DemoPlc(seed=7, cycles_per_snapshot=3)


@pytest.fixture
def server(plc: DemoPlc) -> Iterator[HmiServer]:
    with HmiServer(plc, DEMO_LAYOUT, port=0, token=TOKEN, stream_hz=20.0) as srv:
        yield srv


@pytest.fixture
def context(browser: Any) -> Iterator[Any]:
    # One context per test: its localStorage is the test's own.
    ctx = browser.new_context(viewport={"width": 1600, "height": 1250})
    try:
        yield ctx
    finally:
        ctx.close()


def open_page(context: Any, url: str, errors: list[str]) -> Any:
    page = context.new_page()
    page.on("pageerror", lambda err: errors.append(str(err)))
    page.set_default_timeout(WAIT_MS)
    page.goto(url)
    expect(page.locator("#conn")).to_have_text("live")
    return page


def test_add_by_filter_sparkline_forced_marker_and_reload(
        context: Any, server: HmiServer, plc: DemoPlc) -> None:
    errors: list[str] = []
    page = open_page(context, server.url, errors)
    expect(page.locator("#watch-count")).to_have_text("empty")
    page.fill("#watch-filter", "lm.")
    # lm.x_mm, lm.y_mm, lm.z_mm, lm.iterations, lm.fitted_mT
    expect(page.locator("#watch-matches button[data-add]")).to_have_count(5)
    page.click('#watch-matches button[data-add="lm.x_mm"]')
    # lm.iterations is not in the layout's views: only the page's watch list brings it
    # on every tick, as the full ticks alone would too rarely for a sparkline.
    page.fill("#watch-filter", "iter")
    page.keyboard.press("Enter")
    page.fill("#watch-filter", "tracking.enable")
    page.click('#watch-matches button[data-add="tracking.enable"]')
    rows = page.locator("#watch-body tr[data-watch]")
    expect(rows).to_have_count(3)
    expect(page.locator("#watch-count")).to_have_text("3 of 64")
    expect(page.locator('#watch-matches button[data-add="tracking.enable"]')).to_be_disabled()
    assert server.stream.tick_names[-1] == "lm.iterations"
    x_row = page.locator('#watch-body tr[data-watch="lm.x_mm"]')
    expect(x_row).to_have_attribute("data-quality", "GOOD")
    value = x_row.locator("td.value").inner_text()
    expect(x_row.locator("td.value")).not_to_have_text(value)
    for name in ("lm.x_mm", "lm.iterations"):
        page.wait_for_function(SPARK_DRAWN, arg=name)

    # The forced marker follows the status, as the variables table's.
    enable_row = page.locator('#watch-body tr[data-watch="tracking.enable"]')
    expect(enable_row).not_to_have_attribute("data-forced", "true")
    plc.force("tracking.enable", False, "test")
    expect(enable_row).to_have_attribute("data-forced", "true")
    expect(enable_row.locator("td.value")).to_have_text("FALSE")
    plc.release_force("tracking.enable", "test")
    expect(enable_row).not_to_have_attribute("data-forced", "true")

    page.click('#watch-body button[data-remove="lm.x_mm"]')
    expect(rows).to_have_count(2)
    page.reload()
    expect(page.locator("#conn")).to_have_text("live")
    expect(rows).to_have_count(2)
    assert page.locator("#watch-body tr[data-watch] td.name").all_inner_texts() == [
        "lm.iterations", "tracking.enable"]
    page.wait_for_function(SPARK_DRAWN, arg="lm.iterations")
    # The reloaded page told the stream its list again.
    assert "lm.iterations" in server.stream.tick_names
    page.click("#watch-clear")
    expect(page.locator("#watch-count")).to_have_text("empty")
    page.wait_for_function("() => localStorage.length === 1 && "
                           "JSON.parse(localStorage.getItem(localStorage.key(0))).length === 0")
    assert not errors, errors


def test_two_plcs_on_two_ports_keep_their_own_lists(context: Any, server: HmiServer) -> None:
    errors: list[str] = []
    page = open_page(context, server.url, errors)
    page.fill("#watch-filter", "axis.state")
    page.keyboard.press("Enter")
    expect(page.locator("#watch-body tr[data-watch]")).to_have_count(1)
    expect(page.locator('#watch-body tr[data-watch="axis.state"] td.value')).to_have_text(
        "OPERATION_ENABLED")
    with HmiServer(DemoPlc(seed=8), DEMO_LAYOUT, port=0, token=TOKEN) as other:
        second = open_page(context, other.url, errors)
        expect(second.locator("#watch-count")).to_have_text("empty")
        second.fill("#watch-filter", "lm.z_mm")
        second.keyboard.press("Enter")
        expect(second.locator("#watch-body tr[data-watch]")).to_have_count(1)
        second.close()
    page.reload()
    expect(page.locator("#conn")).to_have_text("live")
    assert page.locator("#watch-body tr[data-watch] td.name").all_inner_texts() == [
        "axis.state"]
    assert not errors, errors
