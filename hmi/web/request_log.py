"""One short log line, not a traceback, for requests aiohttp refuses as malformed.

aiohttp answers an over-long request line or header (over 8190 bytes) or a garbled
request with a 400, and logs ``Error handling request`` with the parser's traceback.
Anyone who can reach the port could fill the PLC's log that way, so such records
become one line, at most one per :data:`QUIET_S`, with the count of those left out.
"""

from __future__ import annotations

import logging
import time

from aiohttp.http_exceptions import HttpProcessingError

SERVER_LOGGER = "aiohttp.server"
QUIET_S = 10.0
"""Shortest interval between two such lines (s)."""


class BadRequestFilter(logging.Filter):
    """Turns aiohttp's parser tracebacks into rate-limited one-line warnings."""

    def __init__(self) -> None:
        super().__init__("hmi-bad-request")
        self.refused = 0
        """Malformed requests seen."""
        self._last_logged = -1e9
        self._left_out = 0

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        if not isinstance(exc, HttpProcessingError):
            return True
        self.refused += 1
        now = time.monotonic()
        if now - self._last_logged < QUIET_S:
            self._left_out += 1
            return False
        reason = " ".join(str(exc.message).split())[:120]
        more = f" ({self._left_out} more since the last line)" if self._left_out else ""
        record.msg = "HMI refused a malformed request (%s %s)%s"
        record.args = (exc.code, reason, more)
        record.exc_info = None
        record.exc_text = None
        record.levelno, record.levelname = logging.WARNING, "WARNING"
        self._last_logged, self._left_out = now, 0
        return True


def install_bad_request_filter() -> BadRequestFilter:
    """Add the filter to aiohttp's server logger once per process; returns it."""
    logger = logging.getLogger(SERVER_LOGGER)
    for existing in logger.filters:
        if isinstance(existing, BadRequestFilter):
            return existing
    added = BadRequestFilter()
    logger.addFilter(added)
    return added
