"""The HMI layout: which process-image variables feed which view of the page.

It comes from the ``hmi:`` section of a project's YAML. Every view is optional; a
missing view is simply not drawn, and a variable named here but absent from the PLC
is shown as "not bound" rather than failing.

Keys (all optional)
-------------------
``title`` : str
    Text in the page header (default ``"Soft PLC"``).
``tracking`` : mapping
    Top view of the cable robot workspace, all in the global frame, mm.

    ``anchors_mm`` (required)
        Cable anchor points on the frame, a list of at least 3 ``[x, y]`` pairs (mm).
        Each cable is drawn from its anchor to the end-effector corner facing it.
    ``ee_size_mm``
        Side of the square end-effector (mm, default 37).
    ``ee_x``, ``ee_y`` (required)
        Variables holding the end-effector centre (mm).
    ``magnet_x``, ``magnet_y``
        Variables holding the estimated magnet position (mm); both or neither.
    ``true_x``, ``true_y``
        Variables holding the true magnet position in simulation (mm); both or neither.
    ``trail_points``
        Points kept in each trail (default 600, i.e. 60 s at the 10 Hz stream).
``sensors`` : mapping
    Heatmaps of the Hall array.

    ``field`` (required)
        Array variable with the measured field, ``rows * cols`` elements, channel
        ``NN = cols * iy + ix`` at ``x = (ix - (cols-1)/2) * pitch_mm``,
        ``y = (iy - (rows-1)/2) * pitch_mm``.
    ``fitted``
        Array variable with the field the estimator fitted (same layout).
    ``rows``, ``cols``
        Grid size (default 5 x 5).
    ``pitch_mm``
        Sensor pitch (mm, default 8).
``trends`` : list of str
    Variables drawn over the last ``trend_window_s``; an array element is named
    ``name[i]``.
``trend_window_s`` : float
    Width of the trend window (s of PLC time, default 60).
``parameters`` : list of str
    Writable variables offered as inputs in the controls view (limits come from the
    PLC's variable info).
``max_clients`` : int
    Live pages (WebSocket streams) served at once (default 20); one more is answered
    503.
``allow_hosts`` : list of str
    Host names the operator's browsers use besides loopback names, IP addresses and
    this machine's name (see :mod:`hmi.web.origin_policy`); ``--hmi-allow-host`` adds more.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from runtime.schema import ListOf, Record, Scalar

_NAME_RE = re.compile(r"^[^\s\[\]]+$")
_ELEMENT_RE = re.compile(r"^(?P<name>[^\s\[\]]+)\[(?P<index>\d+)\]$")


class LayoutError(ValueError):
    """The ``hmi:`` section is invalid.

    Attributes
    ----------
    issues
        One ``(key_path, message)`` per problem, e.g.
        ``("hmi.tracking.anchors_mm", "expected a list of [x, y] pairs, found 3")``.
    """

    def __init__(self, issues: list[tuple[str, str]]) -> None:
        self.issues = list(issues)
        super().__init__("; ".join(f"{key}: {message}" for key, message in self.issues))


@dataclass(frozen=True)
class TrackingView:
    """The CDPR workspace seen from above (global frame, mm)."""

    anchors_mm: tuple[tuple[float, float], ...]
    ee_x: str
    ee_y: str
    ee_size_mm: float = 37.0
    magnet_x: str | None = None
    magnet_y: str | None = None
    true_x: str | None = None
    true_y: str | None = None
    trail_points: int = 600

    def names(self) -> list[str]:
        """Variables this view reads."""
        candidates = [self.ee_x, self.ee_y, self.magnet_x, self.magnet_y]
        candidates += [self.true_x, self.true_y]
        return [name for name in candidates if name is not None]


@dataclass(frozen=True)
class SensorsView:
    """Heatmaps of a rows x cols Hall array."""

    field: str
    fitted: str | None = None
    rows: int = 5
    cols: int = 5
    pitch_mm: float = 8.0

    def names(self) -> list[str]:
        """Variables this view reads."""
        return [self.field] if self.fitted is None else [self.field, self.fitted]


def trend_base_name(entry: str) -> str:
    """The variable behind a trend entry (``"lm.x_mm"`` or ``"sensors.bz_mT[12]"``)."""
    match = _ELEMENT_RE.match(entry)
    return match.group("name") if match else entry


@dataclass(frozen=True)
class HmiLayout:
    """Which variables feed which view; see the module docstring for the keys."""

    title: str = "Soft PLC"
    tracking: TrackingView | None = None
    sensors: SensorsView | None = None
    trends: tuple[str, ...] = ()
    trend_window_s: float = 60.0
    parameters: tuple[str, ...] = field(default_factory=tuple)
    max_clients: int = 20
    allow_hosts: tuple[str, ...] = ()

    def names(self) -> list[str]:
        """Every variable the page's views read, without duplicates, in view order."""
        found: list[str] = []
        if self.tracking is not None:
            found += self.tracking.names()
        if self.sensors is not None:
            found += self.sensors.names()
        found += [trend_base_name(entry) for entry in self.trends]
        found += list(self.parameters)
        return list(dict.fromkeys(found))

    def missing_names(self, known: Mapping[str, Any]) -> list[str]:
        """Variables named by the layout that ``known`` (the PLC's variable info) lacks."""
        return [name for name in self.names() if name not in known]

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form with every default filled in (``GET /api/layout``)."""
        out: dict[str, Any] = {
            "title": self.title,
            "tracking": None,
            "sensors": None,
            "trends": list(self.trends),
            "trend_window_s": self.trend_window_s,
            "parameters": list(self.parameters),
            "max_clients": self.max_clients,
            "allow_hosts": list(self.allow_hosts),
        }
        if self.tracking is not None:
            t = self.tracking
            out["tracking"] = {
                "anchors_mm": [list(a) for a in t.anchors_mm],
                "ee_size_mm": t.ee_size_mm,
                "ee_x": t.ee_x,
                "ee_y": t.ee_y,
                "magnet_x": t.magnet_x,
                "magnet_y": t.magnet_y,
                "true_x": t.true_x,
                "true_y": t.true_y,
                "trail_points": t.trail_points,
            }
        if self.sensors is not None:
            s = self.sensors
            out["sensors"] = {
                "field": s.field,
                "fitted": s.fitted,
                "rows": s.rows,
                "cols": s.cols,
                "pitch_mm": s.pitch_mm,
            }
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, path: str = "hmi") -> HmiLayout:
        """Build and check a layout from the parsed ``hmi:`` section.

        Parameters
        ----------
        data
            The mapping (``None`` or empty gives a layout with no views).
        path
            Key path of ``data`` in the project, used in messages.

        Raises
        ------
        LayoutError
            Every problem found, each naming its key path.
        """
        reader = _Reader()
        if data is None:
            return cls()
        if not isinstance(data, Mapping):
            raise LayoutError([(path, f"expected a mapping, found {_kind(data)}")])
        reader.unknown_keys(data, path, _TOP_KEYS)
        title = reader.text(data, "title", path, default="Soft PLC")
        tracking = _read_tracking(reader, data.get("tracking"), f"{path}.tracking")
        sensors = _read_sensors(reader, data.get("sensors"), f"{path}.sensors")
        trends = reader.names(data, "trends", path, allow_element=True)
        window_s = reader.number(data, "trend_window_s", path, default=60.0, positive=True)
        parameters = reader.names(data, "parameters", path, allow_element=False)
        max_clients = reader.integer(data, "max_clients", path, default=20, minimum=1)
        allow_hosts = reader.hosts(data, "allow_hosts", path)
        if reader.issues:
            raise LayoutError(reader.issues)
        return cls(
            title=title,
            tracking=tracking,
            sensors=sensors,
            trends=tuple(trends),
            trend_window_s=window_s,
            parameters=tuple(parameters),
            max_clients=max_clients,
            allow_hosts=tuple(allow_hosts),
        )


_TOP_KEYS = ("title", "tracking", "sensors", "trends", "trend_window_s", "parameters",
             "max_clients", "allow_hosts")
_HOST_RE = re.compile(r"^[A-Za-z0-9](?:[A-Za-z0-9.-]{0,251}[A-Za-z0-9])?$")
_TRACKING_KEYS = (
    "anchors_mm",
    "ee_size_mm",
    "ee_x",
    "ee_y",
    "magnet_x",
    "magnet_y",
    "true_x",
    "true_y",
    "trail_points",
)
_SENSORS_KEYS = ("field", "fitted", "rows", "cols", "pitch_mm")


def _kind(value: Any) -> str:
    """Short description of a value for messages (``"a str 'abc'"``)."""
    if value is None:
        return "nothing"
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


class _Reader:
    """Collects every problem of a section instead of stopping at the first."""

    def __init__(self) -> None:
        self.issues: list[tuple[str, str]] = []

    def fail(self, key: str, message: str) -> None:
        self.issues.append((key, message))

    def unknown_keys(self, data: Mapping[str, Any], path: str, allowed: Sequence[str]) -> None:
        for key in data:
            if key not in allowed:
                self.fail(f"{path}.{key}", f"unknown key (allowed: {', '.join(allowed)})")

    def text(self, data: Mapping[str, Any], key: str, path: str, default: str) -> str:
        value = data.get(key, default)
        if not isinstance(value, str):
            self.fail(f"{path}.{key}", f"expected a string, found {_kind(value)}")
            return default
        return value

    def name(self, data: Mapping[str, Any], key: str, path: str, required: bool) -> str | None:
        value = data.get(key)
        if value is None:
            if required:
                self.fail(f"{path}.{key}", "required variable name is missing")
            return None
        if not isinstance(value, str) or not _NAME_RE.match(value):
            self.fail(f"{path}.{key}", f"expected a variable name, found {_kind(value)}")
            return None
        return value

    def number(
        self,
        data: Mapping[str, Any],
        key: str,
        path: str,
        default: float,
        positive: bool,
    ) -> float:
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(f"{path}.{key}", f"expected a number, found {_kind(value)}")
            return default
        if positive and not value > 0:
            self.fail(f"{path}.{key}", f"expected a positive number, found {value}")
            return default
        return float(value)

    def integer(
        self, data: Mapping[str, Any], key: str, path: str, default: int, minimum: int
    ) -> int:
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(f"{path}.{key}", f"expected an integer, found {_kind(value)}")
            return default
        if value < minimum:
            self.fail(f"{path}.{key}", f"expected an integer >= {minimum}, found {value}")
            return default
        return value

    def names(self, data: Mapping[str, Any], key: str, path: str, allow_element: bool) -> list[str]:
        expected = "a variable name or name[index]" if allow_element else "a variable name"
        return self._strings(
            data, key, path, "variable names", expected,
            lambda item: _NAME_RE.match(item) is not None
            or (allow_element and _ELEMENT_RE.match(item) is not None))

    def hosts(self, data: Mapping[str, Any], key: str, path: str) -> list[str]:
        found = self._strings(data, key, path, "host names", "a host name",
                              lambda item: _HOST_RE.match(item) is not None)
        return [item.lower() for item in found]

    def _strings(self, data: Mapping[str, Any], key: str, path: str, plural: str,
                 expected: str, accepts: Callable[[str], bool]) -> list[str]:
        """The strings of the list at ``key`` that ``accepts``; one issue per other item."""
        value = data.get(key, [])
        if value is None:
            return []
        if isinstance(value, str) or not isinstance(value, Sequence):
            self.fail(f"{path}.{key}", f"expected a list of {plural}, found {_kind(value)}")
            return []
        found: list[str] = []
        for i, item in enumerate(value):
            if not isinstance(item, str) or not accepts(item):
                self.fail(f"{path}.{key}[{i}]", f"expected {expected}, found {_kind(item)}")
                continue
            found.append(item)
        return found

    def pair(self, first: str | None, second: str | None, path: str, keys: str) -> bool:
        if (first is None) != (second is None):
            self.fail(path, f"give both {keys} or neither")
            return False
        return True


def _read_anchors(reader: _Reader, value: Any, key: str) -> tuple[tuple[float, float], ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) < 3:
        found = f"{len(value)} items" if isinstance(value, Sequence) else _kind(value)
        reader.fail(key, f"expected a list of at least 3 [x, y] pairs, found {found}")
        return ()
    anchors: list[tuple[float, float]] = []
    for i, item in enumerate(value):
        good = (
            isinstance(item, Sequence)
            and not isinstance(item, str)
            and len(item) == 2
            and all(isinstance(c, int | float) and not isinstance(c, bool) for c in item)
        )
        if not good:
            reader.fail(f"{key}[{i}]", f"expected an [x, y] pair of numbers, found {_kind(item)}")
            continue
        anchors.append((float(item[0]), float(item[1])))
    return tuple(anchors)


def _read_tracking(reader: _Reader, data: Any, path: str) -> TrackingView | None:
    if data is None:
        return None
    if not isinstance(data, Mapping):
        reader.fail(path, f"expected a mapping, found {_kind(data)}")
        return None
    start = len(reader.issues)
    reader.unknown_keys(data, path, _TRACKING_KEYS)
    if "anchors_mm" not in data:
        reader.fail(f"{path}.anchors_mm", "required key is missing")
        anchors: tuple[tuple[float, float], ...] = ()
    else:
        anchors = _read_anchors(reader, data["anchors_mm"], f"{path}.anchors_mm")
    ee_x = reader.name(data, "ee_x", path, required=True)
    ee_y = reader.name(data, "ee_y", path, required=True)
    size_mm = reader.number(data, "ee_size_mm", path, default=37.0, positive=True)
    magnet_x = reader.name(data, "magnet_x", path, required=False)
    magnet_y = reader.name(data, "magnet_y", path, required=False)
    true_x = reader.name(data, "true_x", path, required=False)
    true_y = reader.name(data, "true_y", path, required=False)
    reader.pair(magnet_x, magnet_y, path, "magnet_x and magnet_y")
    reader.pair(true_x, true_y, path, "true_x and true_y")
    trail = reader.integer(data, "trail_points", path, default=600, minimum=0)
    if len(reader.issues) > start or ee_x is None or ee_y is None:
        return None
    return TrackingView(
        anchors_mm=anchors,
        ee_x=ee_x,
        ee_y=ee_y,
        ee_size_mm=size_mm,
        magnet_x=magnet_x,
        magnet_y=magnet_y,
        true_x=true_x,
        true_y=true_y,
        trail_points=trail,
    )


def _read_sensors(reader: _Reader, data: Any, path: str) -> SensorsView | None:
    if data is None:
        return None
    if not isinstance(data, Mapping):
        reader.fail(path, f"expected a mapping, found {_kind(data)}")
        return None
    start = len(reader.issues)
    reader.unknown_keys(data, path, _SENSORS_KEYS)
    field_name = reader.name(data, "field", path, required=True)
    fitted = reader.name(data, "fitted", path, required=False)
    rows = reader.integer(data, "rows", path, default=5, minimum=1)
    cols = reader.integer(data, "cols", path, default=5, minimum=1)
    pitch_mm = reader.number(data, "pitch_mm", path, default=8.0, positive=True)
    if len(reader.issues) > start or field_name is None:
        return None
    return SensorsView(field=field_name, fitted=fitted, rows=rows, cols=cols, pitch_mm=pitch_mm)


_VARIABLE = Scalar("str", doc="process-image variable name")
HMI_LAYOUT_SCHEMA = Record(
    fields={
        "title": Scalar("str", default="Soft PLC", doc="text in the page header"),
        "tracking": Record(
            fields={
                "anchors_mm": ListOf(
                    ListOf(Scalar("float"), min_items=2, max_items=2),
                    min_items=3,
                    doc="cable anchor points [x, y] (mm)",
                ),
                "ee_size_mm": Scalar("float", default=37.0, minimum=0.0, doc="EE side (mm)"),
                "ee_x": _VARIABLE,
                "ee_y": _VARIABLE,
                "magnet_x": _VARIABLE,
                "magnet_y": _VARIABLE,
                "true_x": _VARIABLE,
                "true_y": _VARIABLE,
                "trail_points": Scalar("int", default=600, minimum=0, doc="points per trail"),
            },
            required=("anchors_mm", "ee_x", "ee_y"),
            doc="top view of the cable robot workspace",
        ),
        "sensors": Record(
            fields={
                "field": _VARIABLE,
                "fitted": _VARIABLE,
                "rows": Scalar("int", default=5, minimum=1),
                "cols": Scalar("int", default=5, minimum=1),
                "pitch_mm": Scalar("float", default=8.0, minimum=0.0),
            },
            required=("field",),
            doc="heatmaps of the Hall array",
        ),
        "trends": ListOf(_VARIABLE, doc="variables (or name[i]) drawn over the trend window"),
        "trend_window_s": Scalar("float", default=60.0, minimum=0.0, doc="trend window (s)"),
        "parameters": ListOf(_VARIABLE, doc="writable variables offered as inputs"),
        "max_clients": Scalar("int", default=20, minimum=1,
                              doc="live pages served at once (one more gets 503)"),
        "allow_hosts": ListOf(Scalar("str", doc="host name"),
                              doc="host names served besides loopback, IPs and this machine"),
    },
    doc="web HMI layout",
)
"""The same keys as a declarative schema, for the project loader's line:col messages."""
