"""Shared fixtures: every test must leave no thread and no CAN bus behind."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

# The suite's result must not depend on the day, the machine or its example database:
# "ci" (the default) derandomizes every property test (the same examples on every run),
# keeps no database and sets no deadline (a slow machine is not a failing one).
# HYPOTHESIS_PROFILE=explore searches at random with more examples, to look for new
# counterexamples by hand; a counterexample found there becomes an @example.
settings.register_profile(
    "ci", derandomize=True, database=None, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=2000, deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def _alive() -> set[threading.Thread]:
    return {t for t in threading.enumerate() if t.is_alive()}


SERIAL_MODULES = {
    # Real-clock cycles whose timing is what they check, or whose outcome a loaded core
    # could change; and tests on fixed ports of the shipped projects. (The browser
    # tests run on the virtual clock and on ports the OS assigns: parallel.)
    "test_runtime_realtime", "test_check_cycle_compliance", "test_check_cycle_load",
    "test_trust_path", "test_retain", "test_machine_conveyor", "test_cli_too_slow",
    "test_online_change_cli",
}
"""Test modules marked ``serial`` (see tools/setup_and_test.sh)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        module = getattr(item, "module", None)
        if module is not None and module.__name__ in SERIAL_MODULES:
            item.add_marker(pytest.mark.serial)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "foreign_threads(prefix): threads of a third-party tool (the browser "
        "driver) that outlive a test by design")
    try:
        from playwright.sync_api import expect
    except ImportError:
        return
    # Playwright's expect() gives up after 5 s unless told; what a page waits for here
    # (a dry run that parses ST, a PLC process starting) takes longer on a loaded or
    # slow machine. A bounded wait for a state, not a timing assertion.
    expect.set_options(timeout=BROWSER_WAIT_MS)


BROWSER_WAIT_MS = 60_000
"""Longest wait of a browser test's expect() for the state it checks (ms)."""


@pytest.fixture(autouse=True)
def no_leaked_threads(request: pytest.FixtureRequest) -> Iterator[None]:
    """Fail a test that leaves a thread running (closed resources end theirs)."""
    before = _alive()
    marker = request.node.get_closest_marker("foreign_threads")
    foreign: tuple[str, ...] = tuple(marker.args) if marker else ()
    yield
    deadline = time.monotonic() + 2.0
    leaked = _alive() - before
    while leaked and time.monotonic() < deadline:
        time.sleep(0.02)
        leaked = _alive() - before
    leaked = {t for t in leaked if not (foreign and t.name.startswith(foreign))}
    if leaked:
        pytest.fail(f"test leaked threads: {sorted(t.name for t in leaked)}")


@pytest.fixture(autouse=True)
def no_leaked_can_buses() -> Iterator[None]:
    """Fail a test that leaves a python-can virtual bus open."""
    try:
        from can.interfaces import virtual
    except ImportError:
        yield
        return
    before = {k: len(v) for k, v in virtual.channels.items()}
    yield
    after = {k: len(v) for k, v in virtual.channels.items() if len(v) > before.get(k, 0)}
    if after:
        pytest.fail(f"test left python-can virtual buses open on channels {sorted(after)}")


DOCS = Path(__file__).resolve().parents[1] / "docs"
UPDATE_PICTURES = "PLC_UPDATE_README_PICTURES"
"""Set to 1 to let the browser tests rewrite the README's pictures in docs/."""


@pytest.fixture
def readme_picture(tmp_path: Path) -> Callable[[str], Path]:
    """Where a test saves a README picture: ``docs/NAME`` when
    ``PLC_UPDATE_README_PICTURES=1``, else a temporary file (a test run leaves the
    work tree as it was)."""

    def where(name: str) -> Path:
        return DOCS / name if os.environ.get(UPDATE_PICTURES) == "1" else tmp_path / name

    return where


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Debian's Chromium under Playwright, one per test module (skips without either).

    Playwright's sync API keeps an event loop running on the main thread while it is
    open, so a module whose other tests call ``asyncio.run`` opens its browser per test
    instead.
    """
    from tools.compliance.chromium import CHROMIUM, launch_chromium

    if not os.path.exists(CHROMIUM):
        pytest.skip(f"Chromium not found at {CHROMIUM} (CI installs it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        chromium = launch_chromium(pw)
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture
def no_leaked_hmi_threads() -> Iterator[None]:
    """Fails a test that leaves an HMI server thread running (``hmi-*``; Playwright's
    own helper threads are not ours to check)."""
    yield
    leaked = [t for t in threading.enumerate() if t.name.startswith("hmi-")]
    assert not leaked, f"HMI threads left running: {leaked}"


@pytest.fixture
def files(tmp_path: Path) -> Iterator[Path]:
    """The allowed folder of the platform library's file blocks for one test (closed
    and reset after it)."""
    from function_blocks.st_runtime import tc2_files

    tc2_files.set_file_root(tmp_path / "run")
    yield tmp_path / "run"
    tc2_files.close_all()
    tc2_files.set_file_root(None)
