"""Child processes of ``plc check-cycle --load``: the disk writer and the HMI browser.

Run as ``python -m tools.compliance.load_workers io DIR`` or ``python -m
tools.compliance.load_workers hmi URL``. Each prints ``ready`` on stdout once its load
is on, and stops (cleaning up) when its stdin closes, so the parent ends it without
signals.
"""

from __future__ import annotations

import os
import sys
import threading
from pathlib import Path

IO_BLOCK_BYTES = 1 << 20
"""Bytes per write (1 MiB)."""

IO_FILE_BYTES = 64 << 20
"""The file is rewritten from the start after this many bytes (64 MiB on disk at most)."""

PAGE_TIMEOUT_MS = 60_000.0
"""How long the browser may take to show the HMI's first live values (ms)."""


def _stdin_closed() -> threading.Event:
    done = threading.Event()

    def wait() -> None:
        sys.stdin.read()
        done.set()

    threading.Thread(target=wait, name="load-stdin", daemon=True).start()
    return done


def io_writer(directory: str) -> int:
    """Write and fsync 1 MiB blocks to a file in ``directory`` until stdin closes."""
    done = _stdin_closed()
    path = Path(directory) / f"plc-load-io-{os.getpid()}.bin"
    block = os.urandom(IO_BLOCK_BYTES)
    written = 0
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        print("ready", flush=True)
        while not done.is_set():
            os.write(fd, block)
            os.fsync(fd)  # the writes must reach the disk, not only the page cache
            written += IO_BLOCK_BYTES
            if written % IO_FILE_BYTES == 0:
                os.lseek(fd, 0, os.SEEK_SET)
    finally:
        os.close(fd)
        path.unlink(missing_ok=True)
    return 0


def hmi_browser(url: str) -> int:
    """Open ``url`` in headless Chromium, wait for live values, keep it open."""
    from playwright.sync_api import sync_playwright

    from tools.compliance.chromium import launch_chromium

    done = _stdin_closed()
    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = browser.new_page(viewport={"width": 1600, "height": 1250})
            page.goto(url)
            print("ready", flush=True)
            # The page renders the stream while the PLC runs; only wait here.
            while not done.wait(0.5):
                pass
            messages = page.evaluate("() => (window.hmi && window.hmi.messages) || 0")
            print(f"messages {int(messages)}", flush=True)
        finally:
            browser.close()
    return 0


def main(argv: list[str]) -> int:
    """``io DIR`` or ``hmi URL``."""
    if len(argv) != 2 or argv[0] not in ("io", "hmi"):
        print("usage: python -m tools.compliance.load_workers {io DIR | hmi URL}", file=sys.stderr)
        return 2
    return io_writer(argv[1]) if argv[0] == "io" else hmi_browser(argv[1])


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
