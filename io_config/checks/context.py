"""What the section checks share: the document, the diagnostics, what earlier checks built.

Each check in :mod:`io_config.checks` reads its section from :attr:`CheckContext.data`,
reports into :attr:`CheckContext.diag` and adds what it built (tasks, variables,
devices, blocks) to the context, where the checks after it look them up.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.diagnostics import Diagnostics
from io_config.limits import ImageBudget
from io_config.project_specs import AxisSpec, BlockSpec, DeviceSpec, TaskSpec
from runtime.process_image import Variable
from runtime.schema_walk import KeyPath

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_NAME_DOC = "letters, digits and '_' separated by '.'"


@dataclass
class CheckContext:
    """The state the section checks pass along, in the order they run.

    Attributes
    ----------
    path
        The project file.
    data
        The document after the schema pass (defaults filled in, failed values left out).
    diag
        Collector of every problem found.
    budget
        Process image size left under ``plc.limits``, shared by declared and device
        variables.
    tasks
        Checked tasks, by name (the tasks check).
    variables, var_paths
        Declared and device variables and where each was declared (the variables and
        devices checks).
    devices
        Checked, enabled devices (the devices check).
    blocks
        Checked block instances (the blocks check).
    axes
        Checked axes (the axes check).
    """

    path: Path
    data: dict[str, Any]
    diag: Diagnostics
    budget: ImageBudget
    tasks: dict[str, TaskSpec] = field(default_factory=dict)
    variables: dict[str, Variable] = field(default_factory=dict)
    var_paths: dict[str, KeyPath] = field(default_factory=dict)
    devices: dict[str, DeviceSpec] = field(default_factory=dict)
    blocks: dict[str, BlockSpec] = field(default_factory=dict)
    axes: dict[str, AxisSpec] = field(default_factory=dict)

    @classmethod
    def start(cls, path: Path, data: dict[str, Any], diag: Diagnostics) -> CheckContext:
        """A context before any section check ran.

        Parameters
        ----------
        path
            The project file.
        data
            The document after the schema pass.
        diag
            Collector of problems (it already holds those of the schema pass).
        """
        return cls(path, data, diag, ImageBudget.from_settings(data.get("plc", {})))

    @property
    def base_dir(self) -> Path:
        """The project's folder (that of the file given on the command line)."""
        return self.path.parent

    def folder_of(self, path: KeyPath) -> Path:
        """Folder that a relative path at ``path`` is resolved against: that of the
        file it was written in (see ``Diagnostics.folder_of``)."""
        return self.diag.folder_of(path, self.base_dir)

    def name_ok(self, kind: str, name: str, path: KeyPath) -> bool:
        """Whether ``name`` is a valid task, variable, device or block name; reports it if not.

        Parameters
        ----------
        kind
            What is named (``task``, ``variable``, ...), for the message.
        name
            The name as written.
        path
            Where it was written.
        """
        if _NAME.match(name):
            return True
        self.diag.add(path, f"expected a {kind} name of {_NAME_DOC}, found {name!r}")
        return False

    def add_variable(self, var: Variable, path: KeyPath) -> None:
        """Add ``var`` declared at ``path``, or report a duplicate name.

        Parameters
        ----------
        var
            A checked variable.
        path
            Its declaration (a ``variables`` entry or the device that declares it).
        """
        if var.name in self.variables:
            first = self.var_paths[var.name]
            loc = self.diag.locate(first)
            self.diag.add(path, f"duplicate variable name {var.name!r} "
                                f"(first declared at {loc.file}:{loc.line})")
            return
        self.variables[var.name] = var
        self.var_paths[var.name] = path

    def task_of(self, path: KeyPath, given: str | None) -> str:
        """The task an entry at ``path`` runs in: ``given``, or the first task when absent.

        An unknown ``given`` is reported and still returned, so later checks see the
        name the file gave.

        Parameters
        ----------
        path
            The entry (a device, a block, ``trace``); ``task`` is reported below it.
        given
            Its ``task`` setting, or None.
        """
        if given is None:
            return next(iter(self.tasks), "")
        if given not in self.tasks:
            self.diag.add((*path, "task"),
                          f"expected one of the tasks {sorted(self.tasks)}, found {given!r}")
        return given

    def known_variable(self, name: str, path: KeyPath) -> Variable | None:
        """The variable ``name``, or None after reporting it unknown (with a close name).

        Parameters
        ----------
        name
            A variable name as written (a wire, a traced variable).
        path
            Where it was written.
        """
        var = self.variables.get(name)
        if var is None:
            close = [v for v in self.variables if v.split(".")[-1] == name.split(".")[-1]]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.diag.add(path, f"unknown variable {name!r}{hint}")
        return var
