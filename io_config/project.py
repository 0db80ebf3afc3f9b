"""Load a project file: parse, override, validate everything, report all errors at once.

The result, :class:`Project`, holds checked specifications (variables, tasks, devices,
blocks); :mod:`io_config.builder` turns it into a running :class:`runtime.plc.Plc`.
The file is read and schema-checked here (:mod:`io_config.project_schema`); the
checks across sections are :mod:`io_config.checks`, one module per section. The
specifications (:class:`TaskSpec`, :class:`DeviceSpec`, :class:`Wire`,
:class:`BlockSpec`) are defined in :mod:`io_config.project_specs` and imported from
here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.checks import CheckContext, run_checks
from io_config.diagnostics import Diagnostics
from io_config.extends import load_with_extends
from io_config.overrides import apply_overrides
from io_config.project_schema import top_level
from io_config.project_specs import AxisSpec, BlockSpec, DeviceSpec, TaskSpec, Wire
from runtime.errors import ConfigError
from runtime.process_image import Variable
from runtime.schema import MapOf, Record
from runtime.schema_walk import describe, walk

__all__ = ["AxisSpec", "BlockSpec", "DeviceSpec", "Project", "TaskSpec", "Wire", "load_project"]


@dataclass
class Project:
    """A validated project.

    Attributes
    ----------
    path
        The project file.
    data
        The normalized document (defaults filled in).
    variables
        Declared and device variables, by name.
    tasks, devices, blocks
        Checked specifications, in file order.
    axes
        Checked PLCopen axes, in file order.
    """

    path: Path
    data: dict[str, Any]
    variables: dict[str, Variable]
    tasks: dict[str, TaskSpec]
    devices: dict[str, DeviceSpec]
    blocks: dict[str, BlockSpec]
    diagnostics: Diagnostics
    sections_given: frozenset[str] = frozenset()
    axes: dict[str, AxisSpec] = field(default_factory=dict)

    @property
    def base_dir(self) -> Path:
        """Folder that relative paths in the project are resolved against."""
        return self.path.parent

    def section(self, name: str) -> dict[str, Any]:
        """A top-level section as a dict, defaults filled in (empty when not given)."""
        if name not in self.sections_given:
            return {}
        value = self.data.get(name)
        return value if isinstance(value, dict) else {}


def load_project(
    path: str | Path,
    overrides: list[str] | None = None,
    extra_sections: dict[str, MapOf | Record] | None = None,
) -> Project:
    """Read and check a project file.

    Parameters
    ----------
    path
        The YAML file.
    overrides
        ``KEY.PATH=VALUE`` strings from ``--set``.
    extra_sections
        Schemas of sections owned by other layers (``simulation``, ``hmi``).

    Raises
    ------
    ConfigError
        With every problem found, each ``FILE:LINE:COL: key.path: message``.
    """
    p = Path(path)
    diag = Diagnostics(default_file=str(p))
    raw = load_with_extends(p, diag)
    if raw is None:
        diag.raise_if_any()
        raise ConfigError([f"{p}:1:1: <root>: expected a YAML mapping, found an empty file"])
    if not isinstance(raw, dict):
        diag.add((), f"expected a mapping of sections, found {describe(raw)}")
        diag.raise_if_any()
    raw = apply_overrides(raw, overrides or [], diag)
    data = walk(top_level(extra_sections), raw, (), diag, p.parent)
    if not isinstance(data, dict):
        diag.raise_if_any()
        raise ConfigError([f"{p}:1:1: <root>: expected a mapping of sections"])
    ctx = CheckContext.start(p, data, diag)
    run_checks(ctx)
    diag.raise_if_any()
    project = Project(p, data, ctx.variables, ctx.tasks, ctx.devices, ctx.blocks, diag,
                      axes=ctx.axes)
    project.sections_given = frozenset(k for k, v in raw.items() if v is not None)
    return project
