"""Where ``ADSLOGSTR`` messages from compiled Structured Text go.

TwinCAT's ``ADSLOGSTR(msgCtrlMask, msgFmtStr, strArg)`` writes a line to the engineering
error list; here the compiled call hands the formatted text to one process-wide sink.
The default sink prints the line with its message type in lower case (``error: ...``), as
the error list shows it; ``plc st test`` swaps in a sink that collects TcUnit's lines.

The message type is the low bits of ``msgCtrlMask`` (Beckhoff's ``ADSLOG_MSGTYPE_*``
values, which are bit flags and may be combined with others such as
``ADSLOG_MSGTYPE_LOG``).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterator
from contextlib import contextmanager

ADSLOG_MSGTYPE_HINT = 1
ADSLOG_MSGTYPE_WARN = 2
ADSLOG_MSGTYPE_ERROR = 4

LogSink = Callable[[int, str], None]


class LogSeverity(enum.Enum):
    """The severity one ``msgCtrlMask`` names, as the error list spells it."""

    ERROR = "error"
    WARNING = "warning"
    HINT = "hint"


def severity_of(msg_type: int) -> LogSeverity:
    """The severity of a ``msgCtrlMask``: the most severe of its type bits.

    A mask without any of the three type bits counts as a hint, as TwinCAT lists it.
    """
    if msg_type & ADSLOG_MSGTYPE_ERROR:
        return LogSeverity.ERROR
    if msg_type & ADSLOG_MSGTYPE_WARN:
        return LogSeverity.WARNING
    return LogSeverity.HINT


def format_line(msg_type: int, text: str) -> str:
    """One log line as ``plc st test`` prints it: ``error: text``."""
    return f"{severity_of(msg_type).value}: {text}"


def _print_sink(msg_type: int, text: str) -> None:
    print(format_line(msg_type, text), flush=True)


_sink: LogSink = _print_sink


def emit(msg_type: int, text: str) -> None:
    """Hand one ``ADSLOGSTR`` message to the current sink."""
    _sink(msg_type, text)


def set_sink(sink: LogSink | None) -> LogSink:
    """Install ``sink`` (``None``: the default printing sink); return the previous one."""
    global _sink
    previous = _sink
    _sink = sink if sink is not None else _print_sink
    return previous


@contextmanager
def sink_installed(sink: LogSink) -> Iterator[None]:
    """Route messages to ``sink`` inside the ``with`` block, then restore the old one."""
    previous = set_sink(sink)
    try:
        yield
    finally:
        set_sink(previous)
