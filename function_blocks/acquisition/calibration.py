"""Pure parse/serialize of the Hall calibration and baseline files (dicts, no I/O).

The project loader reads the YAML/JSON files and hands the parsed dict here; the
``plc baseline`` command serializes what :class:`AdcToField` captured and writes it.

Calibration file::

    kind: hall_calibration
    version: 1
    channels: 25
    gain: 1.0                    # or a list of 25, or {hes00: 1.002, ...}
    offset_mT: [0.01, ...]       # same forms
    created_utc: "2026-12-15T13:40:00Z"   # optional, when the calibration was made
    project: capsule-tracking    # optional, the project it was made on
    source: plc calibrate ...    # optional, how it was made
    fit: {...}                   # optional, the fit's figures (free-form mapping)

Baseline file::

    kind: hall_baseline
    version: 1
    channels: 25
    baseline_mT: [-0.04, ...]    # same forms as above
    samples: 100                 # optional, how many cycles were averaged
    captured_at_s: 12.5          # optional, PLC clock at capture

Per-channel values: channel ``hesNN`` is element NN. A mapping must name every channel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from runtime.errors import ConfigError

FORMAT_VERSION = 1
_TEXT_KEYS = ("created_utc", "project", "source")
CALIBRATION_KIND = "hall_calibration"
BASELINE_KIND = "hall_baseline"


class CalibrationFileError(ConfigError):
    """A calibration or baseline dict is invalid.

    Attributes
    ----------
    problems
        ``(key_path, message)`` pairs, so that the loader can prefix file:line:col.
    """

    def __init__(self, problems: list[tuple[str, str]]) -> None:
        self.problems = list(problems)
        super().__init__([f"{key}: {msg}" for key, msg in self.problems])


@dataclass(frozen=True)
class HallCalibration:
    """Per-channel correction: ``field_mT = gain * (raw_mT - offset_mT)``.

    Attributes
    ----------
    gain
        Multiplicative correction, shape (n,), dimensionless.
    offset_mT
        Sensor zero offset, shape (n,), mT.
    created_utc
        ISO 8601 time the calibration was made ("" when unknown).
    project
        Project it was made on ("" when unknown).
    source
        How it was made ("" when unknown).
    fit
        The fit's figures as written by ``plc calibrate`` (empty when none).
    """

    gain: np.ndarray
    offset_mT: np.ndarray
    created_utc: str = ""
    project: str = ""
    source: str = ""
    fit: Mapping[str, object] | None = None

    @property
    def channels(self) -> int:
        """Number of channels."""
        return int(self.gain.shape[0])


@dataclass(frozen=True)
class HallBaseline:
    """Background field measured with the magnet absent.

    Attributes
    ----------
    baseline_mT
        Shape (n,), mT, subtracted from the calibrated field.
    samples
        Cycles averaged per channel (0 when unknown).
    captured_at_s
        PLC clock time of the capture, if known.
    """

    baseline_mT: np.ndarray
    samples: int = 0
    captured_at_s: float | None = None

    @property
    def channels(self) -> int:
        """Number of channels."""
        return int(self.baseline_mT.shape[0])


def channel_name(index: int) -> str:
    """Name of channel ``index``: ``hes00`` ... ``hes24`` (``hes100`` past 99)."""
    return f"hes{index:02d}"


def _describe(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _parse_channels_key(
    data: Mapping[str, object], problems: list[tuple[str, str]], channels: int | None
) -> int | None:
    if "channels" not in data:
        return channels
    raw = data["channels"]
    if isinstance(raw, bool) or not isinstance(raw, int) or raw < 1:
        problems.append(("channels", f"expected a positive integer, found {_describe(raw)}"))
        return channels
    if channels is not None and raw != channels:
        problems.append(("channels", f"expected {channels} (the wired channel count), found {raw}"))
        return channels
    return raw


def _parse_per_channel(
    key: str, raw: object, channels: int | None, problems: list[tuple[str, str]]
) -> np.ndarray | float | None:
    """A number, a list of numbers or a mapping hesNN -> number."""
    if isinstance(raw, bool):
        problems.append((key, f"expected a number, a list or a mapping, found {raw!r}"))
        return None
    if isinstance(raw, (int, float)):
        if not math.isfinite(float(raw)):
            problems.append((key, f"expected a finite number, found {raw!r}"))
            return None
        return float(raw)
    values: list[float] = []
    if isinstance(raw, Mapping):
        if channels is None:
            problems.append((key, "a mapping by channel name needs the 'channels' key"))
            return None
        names = {channel_name(i): i for i in range(channels)}
        for name in raw:
            if name not in names:
                last = channel_name(channels - 1)
                problems.append((f"{key}.{name}", f"unknown channel; expected hes00..{last}"))
        missing = [n for n in names if n not in raw]
        if missing:
            problems.append((key, f"missing channels {', '.join(missing[:5])}"
                             + (" ..." if len(missing) > 5 else "")))
            return None
        items = [(f"{key}.{n}", raw[n]) for n in names]
    elif isinstance(raw, (list, tuple)):
        items = [(f"{key}[{i}]", v) for i, v in enumerate(raw)]
        if channels is not None and len(raw) != channels:
            problems.append((key, f"expected {channels} values, found {len(raw)}"))
            return None
        if not raw:
            problems.append((key, "expected at least one value, found an empty list"))
            return None
    else:
        problems.append((key, f"expected a number, a list or a mapping, found {_describe(raw)}"))
        return None
    ok = True
    for path, v in items:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            problems.append((path, f"expected a finite number, found {_describe(v)}"))
            ok = False
        else:
            values.append(float(v))
    return np.asarray(values, dtype=np.float64) if ok else None


def _check_header(
    data: object, kind: str, allowed: set[str], problems: list[tuple[str, str]]
) -> Mapping[str, object] | None:
    if not isinstance(data, Mapping):
        problems.append(("", f"expected a mapping, found {type(data).__name__}"))
        return None
    for key in data:
        if key not in allowed:
            expected = ", ".join(sorted(allowed))
            problems.append((str(key), f"unknown key; expected one of {expected}"))
    if "kind" in data and data["kind"] != kind:
        problems.append(("kind", f"expected {kind!r}, found {_describe(data['kind'])}"))
    if "version" in data and data["version"] != FORMAT_VERSION:
        found = _describe(data["version"])
        problems.append(("version", f"expected {FORMAT_VERSION}, found {found}"))
    return data


def _resolve_length(
    values: dict[str, np.ndarray | float | None], channels: int | None,
    problems: list[tuple[str, str]],
) -> int | None:
    n = channels
    for key, v in values.items():
        if isinstance(v, np.ndarray):
            if n is None:
                n = int(v.shape[0])
            elif v.shape[0] != n:
                problems.append((key, f"expected {n} values, found {v.shape[0]}"))
    return n


def parse_calibration(data: object, channels: int | None = None) -> HallCalibration:
    """Check and convert a calibration dict.

    Parameters
    ----------
    data
        The parsed file (mapping); see the module docstring.
    channels
        Expected channel count (the wired ``counts`` length), or ``None`` to take it
        from the file.

    Raises
    ------
    CalibrationFileError
        Listing every problem with its key path.
    """
    problems: list[tuple[str, str]] = []
    allowed = {"kind", "version", "channels", "gain", "offset_mT", *_TEXT_KEYS, "fit"}
    m = _check_header(data, CALIBRATION_KIND, allowed, problems)
    if m is None:
        raise CalibrationFileError(problems)
    texts = {}
    for key in _TEXT_KEYS:
        value = m.get(key, "")
        if not isinstance(value, str):
            problems.append((key, f"expected a string, found {_describe(value)}"))
            value = ""
        texts[key] = value
    fit = m.get("fit")
    if fit is not None and not isinstance(fit, Mapping):
        problems.append(("fit", f"expected a mapping, found {_describe(fit)}"))
        fit = None
    n = _parse_channels_key(m, problems, channels)
    values = {
        "gain": _parse_per_channel("gain", m.get("gain", 1.0), n, problems),
        "offset_mT": _parse_per_channel("offset_mT", m.get("offset_mT", 0.0), n, problems),
    }
    g = values["gain"]
    if isinstance(g, np.ndarray) and np.any(g <= 0):
        i = int(np.flatnonzero(g <= 0)[0])
        problems.append((f"gain[{i}]", f"expected a positive gain, found {g[i]}"))
    elif isinstance(g, float) and g <= 0:
        problems.append(("gain", f"expected a positive gain, found {g}"))
    n = _resolve_length(values, n, problems)
    if n is None and not problems:
        problems.append(
            ("channels", "no list of values and no 'channels' key: channel count unknown")
        )
    if problems or n is None:
        raise CalibrationFileError(problems)
    return HallCalibration(
        gain=_full(values["gain"], n), offset_mT=_full(values["offset_mT"], n),
        created_utc=texts["created_utc"], project=texts["project"], source=texts["source"],
        fit=fit,
    )


def serialize_calibration(cal: HallCalibration) -> dict[str, object]:
    """The dict form of a calibration (lists of floats), ready to dump as YAML/JSON."""
    out: dict[str, object] = {
        "kind": CALIBRATION_KIND,
        "version": FORMAT_VERSION,
        "channels": cal.channels,
    }
    for key in _TEXT_KEYS:
        if getattr(cal, key):
            out[key] = getattr(cal, key)
    out["gain"] = [float(v) for v in cal.gain]
    out["offset_mT"] = [float(v) for v in cal.offset_mT]
    if cal.fit:
        out["fit"] = dict(cal.fit)
    return out


def parse_baseline(data: object, channels: int | None = None) -> HallBaseline:
    """Check and convert a baseline dict.

    Parameters
    ----------
    data
        The parsed file (mapping); see the module docstring.
    channels
        Expected channel count, or ``None`` to take it from the file.

    Raises
    ------
    CalibrationFileError
        Listing every problem with its key path.
    """
    problems: list[tuple[str, str]] = []
    allowed = {"kind", "version", "channels", "baseline_mT", "samples", "captured_at_s"}
    m = _check_header(data, BASELINE_KIND, allowed, problems)
    if m is None:
        raise CalibrationFileError(problems)
    n = _parse_channels_key(m, problems, channels)
    if "baseline_mT" not in m:
        problems.append(("baseline_mT", "missing required key"))
        raise CalibrationFileError(problems)
    values = {"baseline_mT": _parse_per_channel("baseline_mT", m["baseline_mT"], n, problems)}
    n = _resolve_length(values, n, problems)
    samples = m.get("samples", 0)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
        problems.append(("samples", f"expected a non-negative integer, found {_describe(samples)}"))
        samples = 0
    at = m.get("captured_at_s")
    if at is not None and (isinstance(at, bool) or not isinstance(at, (int, float))):
        problems.append(("captured_at_s", f"expected a number of seconds, found {_describe(at)}"))
        at = None
    if n is None and not problems:
        problems.append(("channels", "a single number needs the 'channels' key"))
    if problems or n is None:
        raise CalibrationFileError(problems)
    return HallBaseline(
        baseline_mT=_full(values["baseline_mT"], n),
        samples=samples,
        captured_at_s=None if at is None else float(at),
    )


def serialize_baseline(baseline: HallBaseline) -> dict[str, object]:
    """The dict form of a baseline, ready to dump as YAML/JSON."""
    out: dict[str, object] = {
        "kind": BASELINE_KIND,
        "version": FORMAT_VERSION,
        "channels": baseline.channels,
        "baseline_mT": [float(v) for v in baseline.baseline_mT],
        "samples": int(baseline.samples),
    }
    if baseline.captured_at_s is not None:
        out["captured_at_s"] = float(baseline.captured_at_s)
    return out


def _full(value: np.ndarray | float | None, n: int) -> np.ndarray:
    if isinstance(value, np.ndarray):
        return value.astype(np.float64, copy=True)
    return np.full(n, 0.0 if value is None else float(value), dtype=np.float64)
