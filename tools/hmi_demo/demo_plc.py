"""A synthetic PLC that satisfies :class:`~hmi.plc_view.PlcView`, for the page alone.

It lets the HMI be developed, demonstrated (``python -m tools.hmi_demo``) and tested without the
runtime: a magnet circles above the workspace, the end-effector follows it with a
deadband, the 5 x 5 array sees a dipole field, and commands and writes are queued and
applied at the next :meth:`DemoPlc.advance` (the "cycle boundary"), as the real PLC
does. Deterministic: the noise comes from a seeded generator and time advances only
in explicit steps. Forces (scalars) show in the snapshots over the computed values.
"""

from __future__ import annotations

import math
import random
import threading
from collections.abc import Callable
from typing import Any

from hmi.plc_view import OPERATOR_COMMANDS, PlcCommand, Snapshot
from runtime.errors import BindingError, StateError
from runtime.faults import Fault
from runtime.plc_state import PlcState

MU0_OVER_4PI = 1e-7
"""Vacuum permeability / 4 pi (T m / A)."""


DEMO_LAYOUT: dict[str, Any] = {
    "title": "Capsule tracking (demo)",
    "tracking": {
        "anchors_mm": [[-400, -400], [400, -400], [400, 400], [-400, 400]],
        "ee_size_mm": 37,
        "ee_x": "axis.ee_x_mm",
        "ee_y": "axis.ee_y_mm",
        "magnet_x": "tracking.magnet_x_mm",
        "magnet_y": "tracking.magnet_y_mm",
        "true_x": "sim.true_x_mm",
        "true_y": "sim.true_y_mm",
    },
    "sensors": {"field": "sensors.bz_filt_mT", "fitted": "lm.fitted_mT", "rows": 5, "cols": 5},
    "trends": ["lm.x_mm", "lm.y_mm", "lm.z_mm"],
    "parameters": ["tracking.deadband_mm", "lowpass.cutoff_hz", "tracking.enable"],
}
"""The layout that fits the demo's variables."""


def _stats(samples: list[float]) -> dict[str, float]:
    """last/min/mean/max/p50/p99 of ``samples`` (ms)."""
    if not samples:
        return dict.fromkeys(("last", "min", "mean", "max", "p50", "p99"), 0.0)
    ordered = sorted(samples)

    def pick(q: float) -> float:
        return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]

    return {
        "last": samples[-1],
        "min": ordered[0],
        "mean": sum(samples) / len(samples),
        "max": ordered[-1],
        "p50": pick(0.5),
        "p99": pick(0.99),
    }


class DemoPlc:
    """Synthetic capsule-tracking PLC.

    Parameters
    ----------
    seed
        Seed of the noise generator.
    dt_s
        Virtual time per cycle (s).
    cycles_per_snapshot
        When > 0, every :meth:`snapshot` first advances this many cycles, so that a
        page polled by the stream shows motion without any clock thread.
    """

    interval_ms = 10.0
    rows = 5
    cols = 5
    pitch_mm = 8.0
    height_mm = 40.0
    moment_Am2 = 3.3
    """Dipole moment of the N45 20 x 10 mm cylinder (A m^2), Br V / mu0."""

    def __init__(self, seed: int = 1, dt_s: float = 0.01, cycles_per_snapshot: int = 0) -> None:
        self._lock = threading.Lock()
        self._rng = random.Random(seed)
        self._dt_s = dt_s
        self._per_snapshot = cycles_per_snapshot
        self.state = PlcState.RUN
        self.time_s = 0.0
        self.cycles = 0
        self.faults: list[dict[str, Any]] = []
        self.applied: list[tuple[str, Any]] = []
        """Commands ``("command", name)`` and writes ``(name, value)`` in applied order."""
        self._pending: list[tuple[str, Any]] = []
        self._exec_ms: list[float] = []
        self._late_ms: list[float] = []
        self._info = self._declare()
        self._values: dict[str, Any] = {name: 0.0 for name in self._info}
        self._values.update({"tracking.deadband_mm": 3.0, "lowpass.cutoff_hz": 5.0})
        self._values["tracking.enable"] = True
        self._values["axis.state"] = "OPERATION_ENABLED"
        self._sinks: list[Callable[[Snapshot], object]] = []
        self._forced: dict[str, dict[str, Any]] = {}
        self.force_events: list[tuple[str, str, str]] = []
        """``(action, name, by)`` of every force and release, in order."""
        self._quality: dict[str, int] = dict.fromkeys(self._info, 0)
        self._stamp: dict[str, float] = dict.fromkeys(self._info, 0.0)
        self._compute()

    # --- PlcView -------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        """See :meth:`hmi.plc_view.PlcView.status`."""
        with self._lock:
            edges = [0.2 * i for i in range(11)]
            counts = [0] * 10
            for value in self._exec_ms[-1000:]:
                counts[min(9, int(value / 0.2))] += 1
            task = {
                "interval_ms": self.interval_ms,
                "cycles": self.cycles,
                "overruns": 0,
                "watchdog_trips": 0,
                "exec_ms": _stats(self._exec_ms[-1000:]),
                "lateness_ms": _stats(self._late_ms[-1000:]),
                "histogram": {"edges_ms": edges, "counts": counts},
            }
            devices = {
                "adc": {
                    "kind": "modbus_tcp",
                    "quality": "GOOD",
                    "stats": {"requests": self.cycles},
                },
            }
            for i in range(1, 5):
                devices[f"winch{i}"] = {
                    "kind": "cia402",
                    "quality": "GOOD",
                    "stats": {"sync": self.cycles},
                }
            return {
                "plc_state": self.state.value,
                "time_s": self.time_s,
                "cycles": self.cycles,
                "faults": [dict(f) for f in self.faults],
                "tasks": {"capsule": task},
                "devices": devices,
                "forces": {"count": len(self._forced), "names": list(self._forced),
                           "suspended": []},
            }

    def snapshot(self) -> Snapshot:
        """See :meth:`hmi.plc_view.PlcView.snapshot`."""
        if self._per_snapshot > 0:
            self.advance(self._per_snapshot)
        return self._make_snapshot()

    def _make_snapshot(self) -> Snapshot:
        with self._lock:
            values = {
                name: (
                    list(value) if isinstance(value, list) else value,
                    self._quality[name],
                    self._stamp[name],
                )
                for name, value in self._values.items()
            }
            for name, entry in self._forced.items():
                values[name] = (entry["value"], 0, self.time_s)
            return self.time_s, self.cycles, values

    def variable_info(self) -> dict[str, dict[str, Any]]:
        """See :meth:`hmi.plc_view.PlcView.variable_info`."""
        return {name: dict(info) for name, info in self._info.items()}

    def command(self, name: str) -> None:
        """See :meth:`hmi.plc_view.PlcView.command`."""
        try:
            command = PlcCommand(name)
        except ValueError:
            command = None
        if command not in OPERATOR_COMMANDS:
            raise ValueError(f"unknown command {name!r}")
        assert command is not None
        with self._lock:
            if command is PlcCommand.START and self.state is not PlcState.STOP:
                raise StateError(f"start needs STOP, the PLC is in {self.state.value}")
            if command is PlcCommand.STOP and self.state is not PlcState.RUN:
                raise StateError(f"stop needs RUN, the PLC is in {self.state.value}")
            self._pending.append(("command", command))

    def write_variable(self, name: str, value: Any) -> None:
        """See :meth:`hmi.plc_view.PlcView.write_variable`."""
        info = self._info.get(name)
        if info is None:
            raise BindingError(f"no variable named {name!r}")
        if not info["writable"]:
            raise PermissionError(f"{name} is read-only")
        value = self._checked(name, info, value)
        with self._lock:
            self._pending.append((name, value))

    # --- forcing (a ForceControl): the snapshots show the forced values ------------

    def force_list(self) -> list[dict[str, Any]]:
        """See :meth:`hmi.plc_view.ForceControl.force_list`."""
        with self._lock:
            return [dict(entry) for entry in self._forced.values()]

    def force(self, name: str, value: Any, by: str) -> dict[str, Any]:
        """See :meth:`hmi.plc_view.ForceControl.force` (any variable, checked as a write)."""
        info = self._info.get(name)
        if info is None or info["area"] == "P":
            raise BindingError(f"no variable named {name!r}")
        if info["shape"]:
            raise ValueError(f"cannot force {name}: the demo forces scalars only")
        checked = self._checked(name, info, value)
        entry = {"name": name, "value": checked, "area": info["area"],
                 "point": "after_latch" if info["area"] == "I" else "before_publish"
                 if info["area"] == "Q" else "both", "by": by, "since": f"{self.time_s:.3f} s"}
        with self._lock:
            self._forced[name] = entry
            self.force_events.append(("force", name, by))
        return dict(entry)

    def release_force(self, name: str, by: str) -> None:
        """See :meth:`hmi.plc_view.ForceControl.release_force`."""
        if name not in self._info:
            raise BindingError(f"no variable named {name!r}")
        with self._lock:
            if self._forced.pop(name, None) is None:
                raise KeyError(f"{name} is not forced")
            self.force_events.append(("release", name, by))

    def release_all_forces(self, by: str) -> list[str]:
        """See :meth:`hmi.plc_view.ForceControl.release_all_forces`."""
        with self._lock:
            names, self._forced = list(self._forced), {}
            self.force_events.append(("release_all", ",".join(names), by))
        return names

    @staticmethod
    def _checked(name: str, info: dict[str, Any], value: Any) -> Any:
        """``value`` as ``name``'s type within its limits (ValueError otherwise)."""
        if info["type"] == "BOOL":
            if not isinstance(value, bool):
                raise ValueError(f"{name} is BOOL, found {type(value).__name__} {value!r}")
        else:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{name} is {info['type']}, found {type(value).__name__}")
            low, high = info["min"], info["max"]
            if (low is not None and value < low) or (high is not None and value > high):
                raise ValueError(f"{name} must be within [{low}, {high}], found {value}")
            value = float(value)
        return value

    # --- simulation ----------------------------------------------------------------

    def advance(self, cycles: int = 1) -> None:
        """Run ``cycles`` cycles: apply queued commands and writes, then move on."""
        with self._lock:
            for _ in range(cycles):
                self._apply_pending()
                if self.state is PlcState.RUN:
                    self.time_s += self._dt_s
                    self.cycles += 1
                    self._exec_ms.append(0.9 + 0.25 * self._rng.random() ** 3)
                    self._late_ms.append(0.05 * self._rng.random())
                    self._compute()
            del self._exec_ms[:-2000]
            del self._late_ms[:-2000]
        sinks = self._sinks
        if sinks:
            snapshot = self._make_snapshot()
            for sink in sinks:
                sink(snapshot)

    def add_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Call ``sink(snapshot)`` after every :meth:`advance` (as ``Plc`` does per publish)."""
        self._sinks = [*self._sinks, sink]

    def remove_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Stop calling ``sink``."""
        self._sinks = [s for s in self._sinks if s != sink]

    def report(self, fault: Fault) -> None:
        """Record a runtime :class:`~runtime.faults.Fault` (as ``Plc.report``)."""
        self.raise_fault(fault.source, fault.code, fault.message, fault.severity.name)

    def raise_fault(self, source: str, code: str, message: str, severity: str = "ERROR") -> None:
        """Record a fault; an ERROR one sends the PLC to ERROR."""
        with self._lock:
            self.faults.append(
                {
                    "source": source,
                    "code": code,
                    "message": message,
                    "severity": severity,
                    "time_s": self.time_s,
                    "cycle": self.cycles,
                    "acknowledged": False,
                }
            )
            if severity == "ERROR":
                self.state = PlcState.ERROR

    def _apply_pending(self) -> None:
        pending, self._pending = self._pending, []
        for name, value in pending:
            self.applied.append((name, value.value if isinstance(value, PlcCommand) else value))
            if value is PlcCommand.START and self.state is PlcState.STOP:
                self.state = PlcState.RUN
            elif value is PlcCommand.STOP and self.state is PlcState.RUN:
                self.state = PlcState.STOP
            elif value is PlcCommand.QUICK_STOP:
                self.state = PlcState.STOP if self.state is PlcState.RUN else self.state
            elif value is PlcCommand.ACK:
                for fault in self.faults:
                    fault["acknowledged"] = True
                if self.state is PlcState.ERROR:
                    self.state = PlcState.STOP
            elif name != "command":
                self._values[name] = value
                self._stamp[name] = self.time_s

    def _declare(self) -> dict[str, dict[str, Any]]:
        def var(
            kind: str = "LREAL",
            shape: list[int] | None = None,
            area: str = "M",
            unit: str = "",
            writable: bool = False,
            low: float | None = None,
            high: float | None = None,
        ) -> dict[str, Any]:
            return {
                "type": kind,
                "shape": shape or [],
                "area": area,
                "unit": unit,
                "writable": writable,
                "min": low,
                "max": high,
            }

        n = self.rows * self.cols
        return {
            "sim.true_x_mm": var(unit="mm"),
            "sim.true_y_mm": var(unit="mm"),
            "sensors.bz_filt_mT": var(shape=[n], area="I", unit="mT"),
            "lm.fitted_mT": var(shape=[n], unit="mT"),
            "lm.x_mm": var(unit="mm"),
            "lm.y_mm": var(unit="mm"),
            "lm.z_mm": var(unit="mm"),
            "lm.iterations": var(kind="DINT"),
            "tracking.magnet_x_mm": var(unit="mm"),
            "tracking.magnet_y_mm": var(unit="mm"),
            "axis.ee_x_mm": var(area="Q", unit="mm"),
            "axis.ee_y_mm": var(area="Q", unit="mm"),
            "axis.cable_mm": var(shape=[4], area="Q", unit="mm"),
            "axis.state": var(kind="STRING"),
            "tracking.deadband_mm": var(unit="mm", writable=True, low=0.5, high=20.0),
            "lowpass.cutoff_hz": var(unit="Hz", writable=True, low=0.1, high=50.0),
            "tracking.enable": var(kind="BOOL", writable=True),
        }

    def _field_mT(self, dx_mm: float, dy_mm: float, z_mm: float) -> list[float]:
        """Bz of a +z dipole at (dx, dy, z) relative to the array centre, per sensor."""
        out: list[float] = []
        for iy in range(self.rows):
            for ix in range(self.cols):
                sx = (ix - (self.cols - 1) / 2) * self.pitch_mm
                sy = (iy - (self.rows - 1) / 2) * self.pitch_mm
                rx, ry, rz = (sx - dx_mm) * 1e-3, (sy - dy_mm) * 1e-3, -z_mm * 1e-3
                r2 = rx * rx + ry * ry + rz * rz
                bz_T = MU0_OVER_4PI * self.moment_Am2 * (3 * rz * rz / r2 - 1) / r2**1.5
                out.append(bz_T * 1e3)
        return out

    def _compute(self) -> None:
        t = self.time_s
        v = self._values
        true_x = 120.0 * math.cos(2 * math.pi * t / 20.0)
        true_y = 90.0 * math.sin(2 * math.pi * t / 13.0)
        z_mm = self.height_mm + 5.0 * math.sin(2 * math.pi * t / 7.0)
        ee_x, ee_y = float(v["axis.ee_x_mm"]), float(v["axis.ee_y_mm"])
        dx, dy = true_x - ee_x, true_y - ee_y
        noise = self._rng.gauss
        v["sim.true_x_mm"], v["sim.true_y_mm"] = true_x, true_y
        v["sensors.bz_filt_mT"] = [b + noise(0.0, 0.01) for b in self._field_mT(dx, dy, z_mm)]
        est_dx, est_dy = dx + noise(0.0, 0.5), dy + noise(0.0, 0.5)
        v["lm.x_mm"], v["lm.y_mm"], v["lm.z_mm"] = est_dx, est_dy, z_mm + noise(0.0, 0.5)
        v["lm.fitted_mT"] = self._field_mT(est_dx, est_dy, float(v["lm.z_mm"]))
        v["lm.iterations"] = 3 + int(self._rng.random() * 4)
        v["tracking.magnet_x_mm"], v["tracking.magnet_y_mm"] = ee_x + est_dx, ee_y + est_dy
        if v["tracking.enable"] and math.hypot(est_dx, est_dy) > float(v["tracking.deadband_mm"]):
            # Follow at a bounded speed, as the real axis does.
            step = min(1.0, 2.5 / max(1e-9, math.hypot(est_dx, est_dy)))
            v["axis.ee_x_mm"], v["axis.ee_y_mm"] = ee_x + step * est_dx, ee_y + step * est_dy
        ex, ey = float(v["axis.ee_x_mm"]), float(v["axis.ee_y_mm"])
        corners = [(-400.0, -400.0), (400.0, -400.0), (400.0, 400.0), (-400.0, 400.0)]
        half = 18.5
        v["axis.cable_mm"] = [
            math.hypot(ax - (ex + math.copysign(half, ax)), ay - (ey + math.copysign(half, ay)))
            for ax, ay in corners
        ]
        for name in v:
            if name not in ("tracking.deadband_mm", "lowpass.cutoff_hz", "tracking.enable"):
                self._stamp[name] = t
