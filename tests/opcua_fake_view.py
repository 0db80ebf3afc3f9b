"""A small PlcView with one variable of each IEC type, for the OPC UA server's tests.

Writes and commands are checked as the PLC checks them (the runtime's own type
coercion and limits) and queued; :meth:`FakeView.advance` is the cycle boundary that
applies them and publishes a new snapshot.
"""

from __future__ import annotations

import threading
from typing import Any

from hmi.plc_view import PlcCommand, Snapshot
from runtime.errors import BindingError, OutOfRangeError, StateError
from runtime.iec_types import IecType

SCALARS: dict[str, tuple[str, Any]] = {
    "io.bool_in": ("BOOL", True),
    "io.sint_v": ("SINT", -5),
    "io.int_v": ("INT", -300),
    "io.dint_v": ("DINT", 70000),
    "io.lint_v": ("LINT", -(2**40)),
    "io.usint_v": ("USINT", 200),
    "io.uint_v": ("UINT", 60000),
    "io.udint_v": ("UDINT", 4_000_000_000),
    "io.ulint_v": ("ULINT", 2**50),
    "io.byte_v": ("BYTE", 0xA5),
    "io.word_v": ("WORD", 0xBEEF),
    "io.dword_v": ("DWORD", 0xDEADBEEF),
    "io.real_v": ("REAL", 1.5),
    "io.lreal_v": ("LREAL", 3.25),
    "io.time_v": ("TIME", 0.25),
    "io.string_v": ("STRING", "hello"),
}


class FakeView:
    """The PLC as the OPC UA server sees it."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.info: dict[str, dict[str, Any]] = {}
        self.values: dict[str, tuple[Any, int, float]] = {}
        for name, (iec, value) in SCALARS.items():
            self._declare(name, iec, [], value, writable=False)
        self._declare("pose.x_mm", "LREAL", [], 12.5, unit="mm", lo=-400.0, hi=400.0,
                      description="capsule x")
        self._declare("sensors.bz_mT", "LREAL", [4], [0.1, 0.2, 0.3, 0.4], unit="mT")
        self._declare("sensors.ok", "BOOL", [3], [True, False, True])
        self._declare("tracker.deadband_mm", "LREAL", [], 2.0, unit="mm", lo=0.0, hi=50.0,
                      writable=True, area="P")
        self._declare("tracker.gain", "INT", [], 3, lo=0.0, hi=10.0, writable=True, area="P")
        self._declare("tracker.enable", "BOOL", [], False, writable=True, area="M")
        self._declare("tracker.label", "STRING", [], "a", writable=True, area="P")
        self.time_s = 1.0
        self.cycle = 1
        self.state = "RUN"
        self.faults: list[dict[str, Any]] = []
        self.pending: list[tuple[str, Any]] = []
        self.applied: list[tuple[str, Any]] = []
        self.commands: list[str] = []
        self.refuse_commands = False
        self.forced: list[str] = []
        self.force_calls: list[tuple[str, Any, str]] = []
        self._snapshot: Snapshot = (self.time_s, self.cycle, dict(self.values))

    def _declare(self, name: str, iec: str, shape: list[int], value: Any, *, unit: str = "",
                 lo: float | None = None, hi: float | None = None, writable: bool = False,
                 area: str = "M", description: str = "") -> None:
        self.info[name] = {"type": iec, "shape": shape, "area": area, "unit": unit,
                           "writable": writable, "min": lo, "max": hi,
                           "description": description or f"{iec} test variable"}
        self.values[name] = (value, 0, 0.5)

    # -- PlcView ---------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        with self._lock:
            stats = {"last": 0.1, "min": 0.05, "mean": 0.1, "max": 0.3, "p50": 0.1, "p99": 0.2}
            return {
                "plc_state": self.state, "time_s": self.time_s, "cycles": self.cycle,
                "faults": [dict(f) for f in self.faults],
                "tasks": {"fast": {"interval_ms": 10.0, "cycles": self.cycle, "overruns": 0,
                                   "watchdog_trips": 0, "exec_ms": stats,
                                   "lateness_ms": stats}},
                "devices": {"adc": {"kind": "modbus_ai", "quality": "GOOD",
                                    "stats": {"reads": 7, "timeouts": 1}}},
                "forces": {"count": len(self.forced), "names": list(self.forced),
                           "suspended": []},
            }

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def variable_info(self) -> dict[str, dict[str, Any]]:
        return {k: dict(v) for k, v in self.info.items()}

    def command(self, name: str) -> None:
        cmd = PlcCommand(name)  # ValueError for an unknown one, as the PLC
        if self.refuse_commands:
            raise StateError("acknowledge the faults before start")
        with self._lock:
            self.commands.append(cmd.value)
            if cmd is PlcCommand.ACK:  # applied at once here: the PLC does it next cycle
                for fault in self.faults:
                    fault["acknowledged"] = True

    def write_variable(self, name: str, value: Any) -> None:
        meta = self.info.get(name)
        if meta is None:
            raise BindingError(f"unknown variable or parameter {name!r}")
        if not meta["writable"]:
            raise PermissionError(f"{name} is not writable")
        checked = IecType(meta["type"]).coerce(value)
        if not isinstance(checked, str):
            if meta["min"] is not None and checked < meta["min"]:
                raise OutOfRangeError(f"expected >= {meta['min']}, found {checked}")
            if meta["max"] is not None and checked > meta["max"]:
                raise OutOfRangeError(f"expected <= {meta['max']}, found {checked}")
        with self._lock:
            self.pending.append((name, checked))

    # -- forcing (a ForceControl): checked as writes, but on any variable --------------

    def force_list(self) -> list[dict[str, Any]]:
        with self._lock:
            return [{"name": n, "by": by} for n, _, by in self.force_calls
                    if n in self.forced]

    def force(self, name: str, value: Any, by: str) -> dict[str, Any]:
        meta = self.info.get(name)
        if meta is None:
            raise BindingError(f"unknown variable {name!r}")
        if name == "io.dint_v":
            raise PermissionError(f"{name} commands a drive: declare 'force: allowed'")
        checked = IecType(meta["type"]).coerce(value)
        if not isinstance(checked, str) and meta["max"] is not None and checked > meta["max"]:
            raise OutOfRangeError(f"cannot force {name}: expected <= {meta['max']}")
        with self._lock:
            self.force_calls.append((name, checked, by))
            if name not in self.forced:
                self.forced.append(name)
        return {"name": name, "value": checked, "by": by}

    def release_force(self, name: str, by: str) -> None:
        if name not in self.info:
            raise BindingError(f"unknown variable {name!r}")
        with self._lock:
            if name not in self.forced:
                raise KeyError(f"{name} is not forced")
            self.forced.remove(name)
            self.force_calls.append((name, None, by))

    def release_all_forces(self, by: str) -> list[str]:
        with self._lock:
            names, self.forced = list(self.forced), []
            self.force_calls.append(("*", None, by))
        return names

    # -- the test's side ---------------------------------------------------------------

    def advance(self, **changes: tuple[Any, int]) -> None:
        """One cycle: apply queued writes, set ``name=(value, quality)``, publish."""
        with self._lock:
            self.time_s += 0.01
            self.cycle += 1
            for name, value in self.pending:
                self.values[name] = (value, 0, self.time_s)
                self.applied.append((name, value))
            self.pending.clear()
            for key, (value, quality) in changes.items():
                name = key.replace("__", ".")
                self.values[name] = (value, quality, self.time_s)
            self._snapshot = (self.time_s, self.cycle, dict(self.values))

    def add_fault(self, source: str, code: str, message: str) -> None:
        with self._lock:
            self.faults.append({"source": source, "code": code, "message": message,
                                "severity": "ERROR", "time_s": self.time_s,
                                "cycle": self.cycle, "acknowledged": False})
