"""Waiting for a condition in a test: polled, with a bound that is not a timing check."""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest


def wait_for(what: str, condition: Callable[[], bool], bound_s: float) -> None:
    """Poll ``condition`` every 20 ms until true; fail after ``bound_s`` (s) with ``what``."""
    deadline = time.monotonic() + bound_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.02)
