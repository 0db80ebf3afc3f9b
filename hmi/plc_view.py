"""The read/command interface the HMI needs from a PLC.

The HMI never touches the process image: it reads immutable snapshots made by the
cycle thread and hands commands and writes to the PLC, which applies them at a cycle
boundary. ``runtime.plc.Plc`` satisfies this protocol; tests use a fake.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from runtime.plc_state import OPERATOR_COMMANDS, PlcCommand

__all__ = ["OPERATOR_COMMANDS", "ForceControl", "OnlineChangeControl", "PlcCommand",
           "PlcView", "Snapshot", "SnapshotValue"]

SnapshotValue = tuple[Any, int, float]
"""One variable in a snapshot: (value, quality 0/1/2 = GOOD/STALE/BAD, timestamp_s).

Arrays arrive as lists."""

Snapshot = tuple[float, int, dict[str, SnapshotValue]]
"""(time_s, cycle, {variable name: SnapshotValue})."""


@runtime_checkable
class PlcView(Protocol):
    """What the HMI server calls on the PLC; every method is called off the cycle thread."""

    def status(self) -> dict[str, Any]:
        """Lifecycle state, clock, faults, task statistics and device health.

        Returns
        -------
        dict
            ``{"plc_state": "RUN"|"STOP"|"ERROR", "time_s": float, "cycles": int,
            "faults": [{"source", "code", "message", "severity", "time_s", "cycle",
            "acknowledged"}], "tasks": {name: {"interval_ms", "cycles", "overruns",
            "watchdog_trips", "exec_ms": {"last", "min", "mean", "max", "p50", "p99"},
            "lateness_ms": {...}, "histogram": {"edges_ms": [...], "counts": [...]}}},
            "devices": {name: {"kind", "quality", "stats": {...}}}}``
        """
        ...

    def snapshot(self) -> Snapshot:
        """An immutable copy of the process image made by the cycle thread."""
        ...

    def variable_info(self) -> dict[str, dict[str, Any]]:
        """Static description of every variable.

        Returns
        -------
        dict
            name -> ``{"type": "LREAL", "shape": [25] or [], "area": "I"|"Q"|"M",
            "unit": str, "writable": bool, "min": float|None, "max": float|None}``
        """
        ...

    def command(self, name: str) -> None:
        """Queue a lifecycle command (``"start"``, ``"stop"``, ``"quick_stop"``, ``"ack"``).

        Raises
        ------
        ValueError
            Unknown command.
        runtime.errors.StateError
            Not allowed in the current state.
        """
        ...

    def write_variable(self, name: str, value: Any) -> None:
        """Check a value now and apply it at the next cycle boundary.

        Raises
        ------
        ValueError
            Wrong type or out of the declared limits (the message says which).
        runtime.errors.BindingError
            Unknown variable name.
        PermissionError
            The variable is not writable from the HMI.
        """
        ...


@runtime_checkable
class ForceControl(Protocol):
    """The force table of a PLC (``runtime.plc.Plc``, its proxy); every method is called
    off the cycle thread and takes effect at the next cycle boundary."""

    def force_list(self) -> list[dict[str, Any]]:
        """The active forces: ``[{"name", "value", "area", "point", "by", "since"}]``."""
        ...

    def force(self, name: str, value: Any, by: str) -> dict[str, Any]:
        """Force a process-image variable; ``by`` names who asks (audited).

        Raises
        ------
        runtime.errors.BindingError
            Unknown variable.
        PermissionError
            A drive's command variable the project does not declare ``force: allowed``.
        ValueError
            Wrong type or outside the declared limits (the message names the variable).
        """
        ...

    def release_force(self, name: str, by: str) -> None:
        """Release one forced variable.

        Raises
        ------
        runtime.errors.BindingError
            Unknown variable.
        KeyError
            Not forced.
        """
        ...

    def release_all_forces(self, by: str) -> list[str]:
        """Release every forced variable; returns their names."""
        ...


@runtime_checkable
class OnlineChangeControl(Protocol):
    """Online change of a PLC (``runtime.plc.Plc`` started by ``plc run``, its proxy);
    called off the cycle thread, it returns once the switch happened (or was refused)."""

    def online_change(self, config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
        """Load ``config`` (None: the running project's file), answer the change set and
        unless ``dry_run`` switch to it at a cycle boundary; ``by`` is audited.

        Returns
        -------
        dict
            ``{"outcome": "applied"|"dry_run"|"unchanged"|"refused"|"invalid"|"failed",
            "errors": [...], "change": {...}, "state": {...}, "switch": {...}, ...}``
            (:mod:`tools.run.online_change_service`).

        Raises
        ------
        ValueError
            ``config`` is not a YAML file of the running project's folder.
        runtime.errors.StateError
            Another change is in progress, or the PLC has no project to change.
        """
        ...
