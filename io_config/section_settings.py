"""The ``trace`` and ``plc.retain`` sections as typed settings, defaults from the schema.

What the builder and the command line read of a checked project, once, with each
default written only in :mod:`io_config.project_schema`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from io_config.project import Project
from io_config.project_schema import RETAIN, TRACE, default_of
from runtime.schema import Record


def setting(section: Mapping[str, Any], record: Record, key: str) -> Any:
    """``section[key]``, or the schema's default of ``key``."""
    return section.get(key, default_of(record, key))


@dataclass(frozen=True)
class TraceSettings:
    """The ``trace:`` section.

    Attributes
    ----------
    path
        CSV file, or None (no trace unless ``--trace`` gives one).
    task
        Task whose cycles are sampled; None: the first task.
    variables
        Names to record; empty: every variable.
    every_cycles
        Sample every N-th cycle.
    """

    path: str | None
    task: str | None
    variables: tuple[str, ...]
    every_cycles: int

    @classmethod
    def from_project(cls, project: Project) -> TraceSettings:
        """The project's trace settings."""
        s = project.section("trace")
        return cls(path=s.get("path") or None, task=s.get("task") or None,
                   variables=tuple(s.get("variables") or ()),
                   every_cycles=int(setting(s, TRACE, "every_cycles")))


@dataclass(frozen=True)
class RetainSettings:
    """The ``plc.retain:`` section.

    Attributes
    ----------
    file
        Retain file (``~`` expanded, relative to the project file); its slots are
        ``FILE.0`` and ``FILE.1``.
    interval_s
        Least PLC time between two writes, s.
    parameters
        Retained block parameters, ``block.param``.
    virtual_clock
        Also restore and save on the virtual clock.
    """

    file: Path
    interval_s: float
    parameters: tuple[str, ...]
    virtual_clock: bool

    @classmethod
    def from_project(cls, project: Project) -> RetainSettings:
        """The project's retain settings."""
        s = project.section("plc").get("retain") or {}
        file = Path(str(s.get("file", ""))).expanduser()
        folder = project.diagnostics.folder_of(("plc", "retain", "file"), project.base_dir)
        return cls(file=file if file.is_absolute() else folder / file,
                   interval_s=float(setting(s, RETAIN, "interval_ms")) * 1e-3,
                   parameters=tuple(s.get("parameters") or ()),
                   virtual_clock=bool(setting(s, RETAIN, "virtual_clock")))
