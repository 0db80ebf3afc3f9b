"""The force table: process-image variables held at a value the engineer chose.

A forced variable keeps its forced value whatever its device or its program says, at
the points of the cycle where that matters (README, "Changing a running machine"):

- an **input** is forced right after the devices' latch, so every block of the cycle
  reads the forced value;
- an **output** is forced right before the devices' publish (and the publish hooks of
  a co-simulated plant), so the device gets the forced value; in ERROR, the safe state
  after a fault, and in the PLC's stop sequence the outputs keep their safe values and
  output forces wait (``suspended``);
- a **memory** variable is forced at both points.

At each cycle boundary, before the operator's writes, the table puts back the value
the device or the program gave last (kept when the force was applied), so that a
released variable is at once what it would have been without the force: a released
input holds the device's value from the next latch on (its last latched one
meanwhile), a released output the program's.

Forces are checked like operator writes (type, ``min``/``max``), refused on the
variables that command a CiA 402 drive (controlword, target) unless the project
declares ``force: allowed`` on them, and audited: every force and release is one
:class:`ForceEvent` (who, when, what), logged and kept for the report. The table
lives in memory only: a restart begins without forces, and the retained values are
captured without them.

Threads: :meth:`ForceTable.force` and :meth:`ForceTable.release` are called from any
thread (HMI, CLI through the HMI); they check, record and publish a new immutable
table at once. The cycle thread picks that table up at its next cycle boundary
(:meth:`ForceTable.sync`) and is the only one that touches the variables.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import UTC, datetime
from enum import Enum
from typing import Any

import numpy as np

from runtime.address import Area
from runtime.errors import BindingError, OutOfRangeError
from runtime.process_image import ProcessImage, Quality, Value, Variable

_log = logging.getLogger(__name__)

MAX_EVENTS = 1000
"""Audit events kept in memory (the oldest are dropped beyond; every one is logged)."""


class ForceAction(Enum):
    """What an audit event records."""

    FORCE = "force"
    """A variable forced (or its forced value changed)."""
    RELEASE = "release"
    """One variable released."""
    RELEASE_ALL = "release_all"
    """Every forced variable released at once."""


class ForcePoint(Enum):
    """Where in the cycle a forced variable takes its value (from its area)."""

    AFTER_LATCH = "after_latch"
    """Inputs: the blocks read the forced value."""
    BEFORE_PUBLISH = "before_publish"
    """Outputs: the devices get the forced value."""
    BOTH = "both"
    """Memory variables: after the latch and again before the publish."""

    @classmethod
    def of(cls, area: Area) -> ForcePoint:
        """The point for a variable of ``area``."""
        if area is Area.INPUT:
            return cls.AFTER_LATCH
        if area is Area.OUTPUT:
            return cls.BEFORE_PUBLISH
        return cls.BOTH


@dataclass(frozen=True)
class Force:
    """One active force.

    Attributes
    ----------
    name
        The variable.
    value
        The forced value, checked against the variable's type and limits (a list for
        an array).
    area
        ``"I"``, ``"Q"`` or ``"M"``.
    point
        Where in the cycle it is applied.
    by
        Who forced it (as the caller named itself: ``hmi 127.0.0.1 (alice@host)``).
    since
        Wall time (UTC, ISO 8601) of the force.
    """

    name: str
    value: Any
    area: str
    point: ForcePoint
    by: str
    since: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form (status, HTTP API, report)."""
        return {"name": self.name, "value": self.value, "area": self.area,
                "point": self.point.value, "by": self.by, "since": self.since}


@dataclass(frozen=True)
class ForceEvent:
    """One audited force or release.

    Attributes
    ----------
    action
        Force, release or release of all.
    names
        The variable(s) concerned.
    value
        The forced value (None for releases).
    by
        Who asked.
    wall_time
        Wall time (UTC, ISO 8601).
    plc_time_s
        The PLC's clock time when it was asked (s).
    """

    action: ForceAction
    names: tuple[str, ...]
    value: Any
    by: str
    wall_time: str
    plc_time_s: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        return {"action": self.action.value, "names": list(self.names), "value": self.value,
                "by": self.by, "wall_time": self.wall_time,
                "plc_time_s": round(self.plc_time_s, 6)}

    def describe(self) -> str:
        """One log line."""
        if self.action is ForceAction.FORCE:
            what = f"{self.names[0]} forced to {self.value!r}"
        elif self.action is ForceAction.RELEASE:
            what = f"{self.names[0]} released"
        else:
            what = f"all forces released ({', '.join(self.names) or 'none active'})"
        return f"{what} by {self.by} at {self.wall_time} (PLC time {self.plc_time_s:.3f} s)"


class ForceRefused(PermissionError):
    """Forcing this variable is not permitted (a drive's command without ``force:
    allowed``)."""


class _Slot:
    """Cycle-thread state of one forced variable: its forced value and the value the
    device or program gave it last (put back at each cycle start)."""

    __slots__ = ("applied_s", "force", "forced", "has_kept", "kept", "kept_quality",
                 "kept_time_s", "var")

    def __init__(self, var: Variable, force: Force, forced: Value) -> None:
        self.var = var
        self.force = force
        self.forced = forced
        self.has_kept = False
        self.kept: Any = np.array(var.value, copy=True) if var.shape else var.value
        self.kept_quality = var.quality
        self.kept_time_s = var.timestamp_s
        self.applied_s = 0.0

    def apply(self, now_s: float) -> None:
        """Keep the value the device or program gave (unless it is still the forced value
        this slot set), then set the forced one."""
        var = self.var
        if not (self.has_kept and self._still_forced(now_s)):
            if var.shape:
                np.copyto(self.kept, var.value)
            else:
                self.kept = var.value
            self.kept_quality, self.kept_time_s = var.quality, var.timestamp_s
            self.has_kept = True
        var.set(self.forced, Quality.GOOD, now_s)
        self.applied_s = now_s

    def _still_forced(self, now_s: float) -> bool:
        """Whether nothing wrote the variable since this slot forced it (at ``now_s``)."""
        var = self.var
        if var.quality is not Quality.GOOD or var.timestamp_s != now_s:
            return False
        if var.shape:
            return bool(np.array_equal(var.value, self.forced))
        return bool(var.value == self.forced)

    def restore(self) -> None:
        """Put back the kept value (once the force applied at least once)."""
        if self.has_kept:
            self.var.set(self.kept, self.kept_quality, self.kept_time_s)

    def reapply(self) -> None:
        """Undo :meth:`restore` between two cycles: the forced value as last applied."""
        if self.has_kept:
            self.var.set(self.forced, Quality.GOOD, self.applied_s)


class ForceTable:
    """Forced variables of one process image, and the audit of every change.

    Parameters
    ----------
    image
        The process image the names refer to.
    """

    def __init__(self, image: ProcessImage) -> None:
        self._image = image
        self._lock = threading.Lock()
        self._forces: dict[str, Force] = {}
        self._values: dict[str, Value] = {}
        self._version = 0
        self._events: list[ForceEvent] = []
        self._applied_version = 0
        self._slots: dict[str, _Slot] = {}
        self._after_latch: tuple[_Slot, ...] = ()
        self._before_publish_out: tuple[_Slot, ...] = ()
        self._before_publish_mem: tuple[_Slot, ...] = ()
        self.plc_time_s = 0.0
        """The PLC's clock time, set by the cycle thread (for the audit)."""
        self.outputs_enabled = True
        """Whether output forces are applied (False in ERROR: the safe values win)."""

    # -- any thread -------------------------------------------------------------------

    def check(self, name: str, value: Any) -> Value:
        """The value ``name`` would be forced to, checked like a write.

        Raises
        ------
        BindingError
            Unknown variable.
        ForceRefused
            A variable that commands a CiA 402 drive, without ``force: allowed``.
        ValueError
            Wrong type or outside the variable's limits (OutOfRangeError); the message
            names the variable.
        """
        var = self._image[name]
        if var.drive_command and not var.force_allowed:
            raise ForceRefused(
                f"{name} commands a drive (its controlword or target): forcing it bypasses "
                f"the program's and the drive's safety logic; declare 'force: allowed' on "
                f"variables.{name} in the project to permit it")
        try:
            return var.checked_value(value)
        except OutOfRangeError as err:
            raise OutOfRangeError(f"cannot force {name}: {err}") from None
        except (ValueError, TypeError, OverflowError) as err:
            raise ValueError(f"cannot force {name}: {err}") from None

    def force(self, name: str, value: Any, by: str) -> Force:
        """Force ``name`` to ``value`` from the next cycle boundary on; audited.

        Forcing a variable already forced changes its value.

        Parameters
        ----------
        name
            A process-image variable.
        value
            The value (a list for an array), checked as by :meth:`check`.
        by
            Who asks, for the audit.

        Raises
        ------
        BindingError, ForceRefused, ValueError
            As :meth:`check`.
        """
        checked = self.check(name, value)
        var = self._image[name]
        shown = checked.tolist() if isinstance(checked, np.ndarray) else checked
        entry = Force(name, shown, var.area.value, ForcePoint.of(var.area), by, _now())
        with self._lock:
            forces = dict(self._forces)
            forces[name] = entry
            values = dict(self._values)
            values[name] = checked
            self._publish(forces, values, ForceAction.FORCE, (name,), shown, by)
        return entry

    def release(self, name: str, by: str) -> None:
        """Release one forced variable at the next cycle boundary; audited.

        Raises
        ------
        BindingError
            Unknown variable.
        KeyError
            Known but not forced.
        """
        self._image[name]  # an unknown name is a BindingError, as for a force
        with self._lock:
            if name not in self._forces:
                raise KeyError(f"{name} is not forced")
            forces = {n: f for n, f in self._forces.items() if n != name}
            values = {n: v for n, v in self._values.items() if n != name}
            self._publish(forces, values, ForceAction.RELEASE, (name,), None, by)

    def release_all(self, by: str) -> list[str]:
        """Release every forced variable; audited (also when none was). Returns the names."""
        with self._lock:
            names = tuple(self._forces)
            self._publish({}, {}, ForceAction.RELEASE_ALL, names, None, by)
        return list(names)

    def forces(self) -> list[Force]:
        """The active forces, in the order they were first forced."""
        return list(self._forces.values())

    def events(self) -> list[ForceEvent]:
        """The audited forces and releases (at most :data:`MAX_EVENTS`, newest last)."""
        with self._lock:
            return list(self._events)

    def __len__(self) -> int:
        return len(self._forces)

    def status(self) -> dict[str, Any]:
        """``{"count", "names", "suspended"}``: what ``/api/status`` shows.

        The forces in effect since the last cycle boundary (a force asked since then is
        not yet in the image); :meth:`forces` lists the asked ones too. A view of
        values marks them from the snapshot's own names
        (:class:`runtime.plc_snapshots.SnapshotValues`), not from here.
        """
        slots = self._slots
        suspended = [] if self.outputs_enabled else [
            n for n, s in slots.items() if s.force.point is ForcePoint.BEFORE_PUBLISH]
        return {"count": len(slots), "names": list(slots), "suspended": suspended}

    def applied(self) -> tuple[str, ...]:
        """The names forced in the image since the last cycle boundary (what a snapshot
        taken now shows forced)."""
        return tuple(self._slots)

    def report(self) -> dict[str, Any]:
        """Active forces and the audit, for the run report."""
        return {"active": [f.as_dict() for f in self.forces()],
                "events": [e.as_dict() for e in self.events()]}

    def _publish(self, forces: dict[str, Force], values: dict[str, Value],
                 action: ForceAction, names: tuple[str, ...], value: Any, by: str) -> None:
        """Swap in a new table and audit the change (under the lock)."""
        event = ForceEvent(action, names, value, by, _now(), self.plc_time_s)
        self._events.append(event)
        if len(self._events) > MAX_EVENTS:
            del self._events[: len(self._events) - MAX_EVENTS]
        self._forces, self._values = forces, values
        self._version += 1
        _log.warning("force: %s", event.describe())

    # -- the cycle thread -------------------------------------------------------------

    @property
    def active(self) -> bool:
        """Whether any force is applied (cheap: the cycle asks it several times)."""
        return bool(self._slots)

    def sync(self) -> None:
        """Take up the changes asked since the last boundary (cycle thread, between
        cycles): a released variable gets back its device's or program's value now."""
        if self._version == self._applied_version:
            return
        with self._lock:
            forces, values, version = self._forces, self._values, self._version
        slots: dict[str, _Slot] = {}
        for name, entry in forces.items():
            slot = self._slots.get(name)
            if slot is None:
                slot = _Slot(self._image[name], entry, values[name])
            else:
                slot.force, slot.forced = entry, values[name]
            slots[name] = slot
        for name, slot in self._slots.items():
            if name not in slots:
                slot.restore()
        self._slots = slots
        self._after_latch = _at(slots.values(), ForcePoint.AFTER_LATCH, ForcePoint.BOTH)
        self._before_publish_out = _at(slots.values(), ForcePoint.BEFORE_PUBLISH)
        self._before_publish_mem = _at(slots.values(), ForcePoint.BOTH)
        self._applied_version = version

    def restore(self) -> None:
        """Cycle boundary (before the writes): every forced variable back to its
        unforced value, until the next apply."""
        for slot in self._slots.values():
            slot.restore()

    def reapply(self) -> None:
        """Between two cycles, after a :meth:`restore` for a reader that must see the
        unforced values (the retain capture): the forced values back as they were."""
        for slot in self._slots.values():
            slot.reapply()

    def apply_after_latch(self, now_s: float) -> None:
        """After the devices' latch: forced inputs and memory variables."""
        for slot in self._after_latch:
            slot.apply(now_s)

    def apply_before_publish(self, now_s: float) -> None:
        """Before the devices' publish: forced outputs (unless suspended) and memory."""
        if self.outputs_enabled:
            for slot in self._before_publish_out:
                slot.apply(now_s)
        else:
            for slot in self._before_publish_out:
                slot.has_kept = False  # the safe values are set anew each cycle
        for slot in self._before_publish_mem:
            slot.apply(now_s)


def _at(slots: Iterable[_Slot], *points: ForcePoint) -> tuple[_Slot, ...]:
    return tuple(s for s in slots if s.force.point in points)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


__all__ = ["BindingError", "Force", "ForceAction", "ForceEvent", "ForcePoint",
           "ForceRefused", "ForceTable"]
