"""``plc watch``: print the changes of variables of a running PLC, through its HMI.

The command checks the names against ``GET /api/variables`` once, then follows the
HMI's live stream (``/api/stream``) as the page does and tells it the names it
watches, so every tick carries them: the PLC's cost is that of one more page (the
tick's snapshot and encoding are shared by every client; nothing runs on the cycle
thread). Each changed value, quality or forced state is one line, at most ``--rate``
lines per second per variable (:mod:`tools.commands.watch_lines`).

Exit codes: 0 at the end of ``--duration`` or on Ctrl-C; 2 for an unknown name (with
the close ones) or a bad command line; 1 when no PLC answers or its HMI closes the
stream.
"""

from __future__ import annotations

import asyncio
import datetime as dt
import difflib
import json
import os
import sys
import time
import urllib.parse
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import aiohttp

from hmi.web.auth import TOKEN_ENV
from hmi.web.stream import MAX_NAME_CHARS, MAX_WATCH_NAMES
from tools.commands.console import EXIT_CONFIG, EXIT_FAIL, EXIT_OK
from tools.commands.watch_lines import ChangeThrottle, WatchSample, format_line, samples_of

DEFAULT_URL = "http://127.0.0.1:8080/"
DEFAULT_RATE_HZ = 2.0
"""Lines per second per variable unless told (a terminal a human reads)."""
MAX_RATE_HZ = 100.0
CONNECT_TIMEOUT_S = 10.0
"""Longest wait for the HMI to answer the name check and accept the stream (s)."""
SILENCE_TIMEOUT_S = 10.0
"""A stream without a message for this long is taken as lost (it ticks at 10 Hz)."""


class WatchCommandError(Exception):
    """A refusal of ``plc watch``, with its exit code."""

    def __init__(self, message: str, code: int = EXIT_CONFIG) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class WatchOptions:
    """The checked command line of ``plc watch``.

    Attributes
    ----------
    names
        The variables, each once, in the order given.
    url
        The HMI's address, ending in ``/``.
    rate_hz
        Lines per second per variable, at most.
    duration_s
        How long to watch (s); None: until Ctrl-C.
    token
        The HMI's bearer token, sent if given (reading needs none today).
    """

    names: tuple[str, ...]
    url: str
    rate_hz: float
    duration_s: float | None
    token: str | None


def options_from(names: Sequence[str], url: str | None, rate_hz: float | None,
                 duration_s: float | None, token: str | None) -> WatchOptions:
    """Check the command line.

    Raises
    ------
    WatchCommandError
        No name, too many, a bad URL, rate or duration (exit 2).
    """
    unique = tuple(dict.fromkeys(names))
    if not unique:
        raise WatchCommandError("plc watch: expected at least one variable NAME")
    if len(unique) > MAX_WATCH_NAMES:
        raise WatchCommandError(f"plc watch: {len(unique)} variables: the HMI streams "
                                f"{MAX_WATCH_NAMES} at most to one client")
    long = next((n for n in unique if len(n) > MAX_NAME_CHARS), None)
    if long is not None:
        raise WatchCommandError(f"plc watch: a name of {len(long)} characters: "
                                f"{MAX_NAME_CHARS} at most")
    url = url or DEFAULT_URL
    parsed = urllib.parse.urlsplit(url)
    if parsed.scheme not in ("http", "https") or not parsed.netloc:
        raise WatchCommandError(f"plc watch: expected --url http://HOST:PORT/, found {url!r}")
    rate = DEFAULT_RATE_HZ if rate_hz is None else rate_hz
    if not 0.0 < rate <= MAX_RATE_HZ:
        raise WatchCommandError(f"plc watch: expected --rate in (0, {MAX_RATE_HZ:g}] Hz, "
                                f"found {rate:g}")
    if duration_s is not None and not duration_s > 0.0:
        raise WatchCommandError(f"plc watch: expected --duration > 0 s, found {duration_s:g}")
    return WatchOptions(unique, url if url.endswith("/") else url + "/", rate, duration_s,
                        token or os.environ.get(TOKEN_ENV) or None)


def unknown_name_message(unknown: Sequence[str], known: Sequence[str]) -> str:
    """One line naming each unknown name with the PLC's names closest to it."""
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=4, cutoff=0.6)
        if not close:
            close = sorted(k for k in known if name.lower() in k.lower())[:4]
        hint = f"close: {', '.join(close)}" if close else "none is close"
        parts.append(f"{name!r} ({hint})")
    noun = "variable" if len(unknown) == 1 else "variables"
    return f"plc watch: unknown {noun} {'; '.join(parts)}: GET /api/variables lists them all"


Printer = Callable[[str], None]


def watch_command(options: WatchOptions, out: Printer | None = None,
                  clock: Callable[[], float] = time.monotonic) -> int:
    """Run ``plc watch``: the lines on ``out`` (else stdout), the exit code.

    ``clock`` (s, monotonic) paces the rate and the duration.
    """
    printer = out or _print_line
    throttle = ChangeThrottle(options.names, options.rate_hz)
    width = max(len(n) for n in options.names)

    def emit(lines: list[tuple[str, WatchSample]]) -> None:
        wall = dt.datetime.now(dt.UTC)
        for name, sample in lines:
            printer(format_line(wall, name, sample, width))

    try:
        asyncio.run(_watch(options, throttle, emit, clock))
    except WatchCommandError as err:
        print(str(err), file=sys.stderr)
        return err.code
    except KeyboardInterrupt:
        # Ctrl-C is how a watch ends: the changes held back by the rate still count.
        emit(throttle.flush(clock()))
        return EXIT_OK
    emit(throttle.flush(clock()))
    return EXIT_OK


def _print_line(line: str) -> None:
    # Flushed per line: `plc watch ... | grep` sees a change when it happens.
    print(line, flush=True)


async def _watch(options: WatchOptions, throttle: ChangeThrottle,
                 emit: Callable[[list[tuple[str, WatchSample]]], None],
                 clock: Callable[[], float]) -> None:
    headers = {"Authorization": f"Bearer {options.token}"} if options.token else {}
    timeout = aiohttp.ClientTimeout(total=None, sock_connect=CONNECT_TIMEOUT_S)
    try:
        async with aiohttp.ClientSession(headers=headers, timeout=timeout) as session:
            known = await _variable_names(session, options.url)
            unknown = [n for n in options.names if n not in known]
            if unknown:
                raise WatchCommandError(unknown_name_message(unknown, sorted(known)))
            stream_url = "ws" + options.url[len("http"):] + "api/stream"
            async with session.ws_connect(stream_url) as ws:
                await ws.send_str(json.dumps({"type": "watch", "names": list(options.names)}))
                await _follow(ws, options, throttle, emit, clock)
    except aiohttp.WSServerHandshakeError as err:
        raise WatchCommandError(f"plc watch: the HMI at {options.url} refused the live "
                                f"stream: HTTP {err.status} {err.message}", EXIT_FAIL) from None
    except (aiohttp.ClientError, OSError, TimeoutError) as err:
        raise WatchCommandError(f"plc watch: no PLC answers at {options.url} "
                                f"({_reason(err)}): is plc run serving its HMI there "
                                f"(--url)?", EXIT_FAIL) from None


def _reason(err: BaseException) -> str:
    """``Connection refused`` rather than aiohttp's sentence around it."""
    cause = err.os_error if isinstance(err, aiohttp.ClientConnectorError) else err
    if isinstance(cause, OSError) and cause.errno:
        return os.strerror(cause.errno)
    if isinstance(err, TimeoutError):
        return f"no answer within {CONNECT_TIMEOUT_S:g} s"
    return f"{type(err).__name__}: {err}"


async def _variable_names(session: aiohttp.ClientSession, url: str) -> set[str]:
    async with asyncio.timeout(CONNECT_TIMEOUT_S):
        async with session.get(url + "api/variables") as response:
            if response.status != 200:
                raise WatchCommandError(f"plc watch: the HMI at {url} answered HTTP "
                                        f"{response.status} to GET /api/variables",
                                        EXIT_FAIL)
            payload: Any = await response.json(content_type=None)
    if not isinstance(payload, dict):
        raise WatchCommandError(f"plc watch: {url} is not a PLC's HMI (GET /api/variables "
                                f"gave no name list)", EXIT_FAIL)
    return set(payload)


async def _follow(ws: aiohttp.ClientWebSocketResponse, options: WatchOptions,
                  throttle: ChangeThrottle,
                  emit: Callable[[list[tuple[str, WatchSample]]], None],
                  clock: Callable[[], float]) -> None:
    """Read the stream until the duration is over; print what the throttle lets out."""
    end = None if options.duration_s is None else clock() + options.duration_s
    while True:
        wait_s = SILENCE_TIMEOUT_S if end is None else min(SILENCE_TIMEOUT_S, end - clock())
        if wait_s <= 0.0:
            return
        try:
            msg = await ws.receive(timeout=wait_s)
        except TimeoutError:
            if end is not None and clock() >= end:
                return
            raise WatchCommandError(f"plc watch: no message from {options.url} for "
                                    f"{SILENCE_TIMEOUT_S:g} s: the stream is lost",
                                    EXIT_FAIL) from None
        if msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSING,
                        aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
            reason = f" ({ws.close_code}: {msg.extra})" if msg.extra else ""
            raise WatchCommandError(f"plc watch: the HMI at {options.url} closed the live "
                                    f"stream{reason}: has the PLC stopped?", EXIT_FAIL)
        if msg.type is not aiohttp.WSMsgType.TEXT:
            continue
        try:
            message = json.loads(msg.data)
        except ValueError:
            continue
        if not isinstance(message, dict):
            continue
        if message.get("type") == "watch_refused":
            raise WatchCommandError(f"plc watch: the HMI refused the names: "
                                    f"{message.get('error')}")
        if message.get("type") == "update":
            emit(throttle.observe(clock(), samples_of(message, options.names)))
