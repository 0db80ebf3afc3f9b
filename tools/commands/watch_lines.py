"""What ``plc watch`` prints: one line per changed value, at most ``rate`` per variable.

Pure logic, no I/O: the lines are made from the stream's samples and the times the
caller passes in, so both are tested without a clock.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

QUALITY_NAMES = ("GOOD", "STALE", "BAD")
"""Quality number (0/1/2) -> name, as the HMI sends it (``hmi.web.api.QUALITY_NAMES``)."""


@dataclass(frozen=True)
class WatchSample:
    """One variable as one stream message shows it.

    Attributes
    ----------
    value
        The value (JSON-decoded: bool, int, float, str, list, or None for NaN).
    quality
        0 GOOD, 1 STALE, 2 BAD.
    forced
        Whether the variable is forced (``status.forces.names``).
    plc_time_s
        The PLC time of the message (s).
    """

    value: Any
    quality: int
    forced: bool
    plc_time_s: float

    def shown(self) -> tuple[str, str, bool]:
        """What a line shows of the sample: a change of any of these is a change."""
        return format_value(self.value), quality_name(self.quality), self.forced


def quality_name(quality: int) -> str:
    """``GOOD``, ``STALE`` or ``BAD`` (anything unexpected counts as BAD)."""
    return QUALITY_NAMES[quality] if 0 <= quality < len(QUALITY_NAMES) else "BAD"


def format_value(value: Any) -> str:
    """A value as IEC text: ``TRUE``/``FALSE``, shortest round-trip numbers, quoted text.

    ``None`` is what the HMI sends for NaN and for a variable without a value yet.
    """
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return "'" + value.replace("'", "$'") + "'"
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def format_line(wall: dt.datetime, name: str, sample: WatchSample, name_width: int = 0) -> str:
    """``HH:MM:SS.mmmZ  PLCTIME s  NAME  VALUE  QUALITY[  FORCED]``.

    Parameters
    ----------
    wall
        When the change was seen (UTC wall clock).
    name
        The variable.
    sample
        Its value, quality and forced state, and the PLC time of the message.
    name_width
        Names are padded to this width (the longest watched name), so values align.
    """
    stamp = wall.astimezone(dt.UTC).strftime("%H:%M:%S.%f")[:-3] + "Z"
    value, quality, forced = sample.shown()
    line = f"{stamp}  {sample.plc_time_s:10.3f} s  {name:<{name_width}}  {value}  {quality}"
    return line + "  FORCED" if forced else line


class ChangeThrottle:
    """Which changes to print now: at most one line per variable per ``1 / rate_hz``.

    A change seen while its variable printed less than a period ago waits and is
    printed (its latest value only) once the period is over; a change back to what was
    printed last is no change. The first sample of each variable is printed at once.

    Parameters
    ----------
    names
        The watched variables (the order of the lines of one moment).
    rate_hz
        Lines per second per variable, at most (> 0).
    """

    def __init__(self, names: Sequence[str], rate_hz: float) -> None:
        if not rate_hz > 0.0 or not math.isfinite(rate_hz):
            raise ValueError(f"expected a rate > 0 Hz, found {rate_hz}")
        self._names = list(dict.fromkeys(names))
        self._period_s = 1.0 / rate_hz
        self._shown: dict[str, tuple[str, str, bool]] = {}
        self._shown_at_s: dict[str, float] = {}
        self._pending: dict[str, WatchSample] = {}

    def observe(self, now_s: float, samples: Mapping[str, WatchSample]
                ) -> list[tuple[str, WatchSample]]:
        """Take one message's samples at ``now_s`` (s, monotonic); the lines due now."""
        for name in self._names:
            sample = samples.get(name)
            if sample is None:
                continue
            if sample.shown() == self._shown.get(name):
                self._pending.pop(name, None)
            else:
                self._pending[name] = sample
        return self._take(self._due(now_s), now_s)

    def flush(self, now_s: float) -> list[tuple[str, WatchSample]]:
        """Every change still waiting, whatever the rate (the command is ending)."""
        return self._take([n for n in self._names if n in self._pending], now_s)

    def _due(self, now_s: float) -> Iterable[str]:
        for name in self._names:
            if name not in self._pending:
                continue
            last = self._shown_at_s.get(name)
            # A hair of tolerance: a 10 Hz stream at --rate 10 must not skip every
            # other message for a microsecond of jitter.
            if last is None or now_s - last >= self._period_s * (1.0 - 1e-3):
                yield name

    def _take(self, names: Iterable[str], now_s: float) -> list[tuple[str, WatchSample]]:
        lines = []
        for name in list(names):
            sample = self._pending.pop(name)
            self._shown[name] = sample.shown()
            self._shown_at_s[name] = now_s
            lines.append((name, sample))
        return lines


def samples_of(message: Mapping[str, Any], names: Iterable[str]) -> dict[str, WatchSample]:
    """The watched variables one stream ``update`` message carries.

    A message without a name (a tick that carries only the views' variables) gives
    no sample of it; a malformed entry is skipped.
    """
    values = message.get("values")
    status = message.get("status")
    forces = status.get("forces") if isinstance(status, dict) else None
    forced_names = forces.get("names") if isinstance(forces, dict) else None
    forced = set(forced_names) if isinstance(forced_names, list) else set()
    time_s = message.get("time_s")
    plc_time_s = float(time_s) if isinstance(time_s, int | float) else math.nan
    samples: dict[str, WatchSample] = {}
    if not isinstance(values, dict):
        return samples
    for name in names:
        entry = values.get(name)
        if not isinstance(entry, list) or len(entry) < 2 or not isinstance(entry[1], int):
            continue
        samples[name] = WatchSample(entry[0], entry[1], name in forced, plc_time_s)
    return samples
