"""What differs between the running project and a changed one, and what cannot change online.

:func:`diff_projects` compares two loaded, validated :class:`~io_config.project.Project`
objects: the blocks added, removed, whose code changed (an ST POU's generated text, a
Python block's class), whose parameters or wiring changed; the variables added,
removed, retyped or re-declared; the task call lists changed. Its
:attr:`ChangeSet.restart_reasons` are the differences an online change refuses, each
with its reason and "needs a restart": devices and their mapping, axes, tasks and
their settings (intervals, priorities, watchdogs), the I/O variables (the process
image layout the devices write and read), the retained items, and the sections read
once at start (``plc``, ``trace``, ``hmi``, ``opcua``, the simulation).
"""

from __future__ import annotations

import hashlib
import marshal
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from io_config.project import BlockSpec, Project
from runtime.address import Area
from runtime.process_image import Variable

ONLINE_SECTIONS = frozenset({"project", "variables", "blocks", "st_sources", "tasks",
                             "devices", "axes"})
"""Sections compared item by item; any other section that differs needs a restart."""

_TYPE_KEYS = ("area", "iec_type", "shape")
_DECLARED_KEYS = ("unit", "minimum", "maximum", "writable", "description", "initial",
                  "safe_value", "address", "drive_command", "force_allowed")
"""Declared attributes of a variable besides its type; a memory variable's change online."""


@dataclass
class BlockChanges:
    """The blocks' part of a change set (names in file order)."""

    added: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)
    code_changed: list[str] = field(default_factory=list)
    recompiled: list[str] = field(default_factory=list)
    """Same code, new class (its ST library was compiled again for another POU's edit):
    a new instance that takes the old one's state, not listed as a code change."""
    params_changed: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)
    """block -> param -> ``{"from": old, "to": new}`` (project values)."""
    wiring_changed: list[str] = field(default_factory=list)
    """Inputs or outputs wired otherwise, or moved to another task."""


@dataclass
class VariableChanges:
    """The variables' part of a change set."""

    added: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)
    retyped: dict[str, dict[str, str]] = field(default_factory=dict)
    """name -> ``{"from": "M DINT", "to": "M LREAL[3]"}``."""
    redeclared: dict[str, list[str]] = field(default_factory=dict)
    """name -> the declared attributes that changed (limits, unit, ...)."""


@dataclass
class ChangeSet:
    """Everything that differs between two projects.

    Attributes
    ----------
    blocks, variables
        What differs.
    tasks
        task -> ``{"before": [blocks], "after": [blocks]}`` for the call lists changed.
    restart_reasons
        What cannot change online, one sentence each; empty when the change can be
        applied.
    """

    blocks: BlockChanges = field(default_factory=BlockChanges)
    variables: VariableChanges = field(default_factory=VariableChanges)
    tasks: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    restart_reasons: list[str] = field(default_factory=list)

    @property
    def empty(self) -> bool:
        """Nothing differs."""
        b, v = self.blocks, self.variables
        return not (b.added or b.removed or b.code_changed or b.recompiled
                    or b.params_changed or b.wiring_changed or v.added or v.removed
                    or v.retyped or v.redeclared or self.tasks or self.restart_reasons)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form (the answer of ``POST /api/online-change``)."""
        b, v = self.blocks, self.variables
        return {
            "blocks": {"added": b.added, "removed": b.removed, "code_changed": b.code_changed,
                       "recompiled": b.recompiled, "params_changed": _plain(b.params_changed),
                       "wiring_changed": b.wiring_changed},
            "variables": {"added": v.added, "removed": v.removed, "retyped": v.retyped,
                          "redeclared": v.redeclared},
            "tasks": self.tasks,
            "restart_reasons": self.restart_reasons,
        }


def diff_projects(old: Project, new: Project) -> ChangeSet:
    """The change set from the running project ``old`` to ``new`` (both validated)."""
    change = ChangeSet()
    _diff_sections(old, new, change)
    _diff_tasks(old, new, change)
    _diff_devices(old, new, change)
    _diff_axes(old, new, change)
    _diff_variables(old, new, change)
    _diff_blocks(old, new, change)
    return change


def _diff_sections(old: Project, new: Project, change: ChangeSet) -> None:
    names = sorted((set(old.data) | set(new.data)) - ONLINE_SECTIONS)
    for name in names:
        if _differs(old.section(name), new.section(name)):
            change.restart_reasons.append(
                f"{name}: the section changed; it is read once at start: needs a restart")


def _diff_tasks(old: Project, new: Project, change: ChangeSet) -> None:
    for name in old.tasks.keys() - new.tasks.keys():
        change.restart_reasons.append(f"tasks.{name}: task removed: needs a restart")
    for name in new.tasks.keys() - old.tasks.keys():
        change.restart_reasons.append(f"tasks.{name}: task added: needs a restart")
    for name, spec in new.tasks.items():
        before = old.tasks.get(name)
        if before is None:
            continue
        for key in sorted(set(before.settings) | set(spec.settings)):
            if _differs(before.settings.get(key), spec.settings.get(key)):
                change.restart_reasons.append(
                    f"tasks.{name}.{key}: changed from {_shown(before.settings.get(key))} to "
                    f"{_shown(spec.settings.get(key))}; the scheduler's plan and the watchdog "
                    f"are fixed at start: needs a restart")
        if before.devices != spec.devices:
            change.restart_reasons.append(f"tasks.{name}: its devices changed (the latch "
                                          f"and publish order): needs a restart")
        if before.blocks != spec.blocks:
            change.tasks[name] = {"before": list(before.blocks), "after": list(spec.blocks)}


def _diff_devices(old: Project, new: Project, change: ChangeSet) -> None:
    for name in sorted(old.devices.keys() ^ new.devices.keys()):
        what = "removed" if name in old.devices else "added"
        change.restart_reasons.append(f"devices.{name}: device {what}; devices are opened "
                                      f"and configured at start: needs a restart")
    for name, spec in new.devices.items():
        before = old.devices.get(name)
        if before is None:
            continue
        if before.driver is not spec.driver or _differs(before.settings, spec.settings):
            change.restart_reasons.append(
                f"devices.{name}: its settings or mapping changed; a device is configured "
                f"when it is opened: needs a restart")


def _diff_axes(old: Project, new: Project, change: ChangeSet) -> None:
    for name in sorted(old.axes.keys() | new.axes.keys()):
        a, b = old.axes.get(name), new.axes.get(name)
        if a is None or b is None or (a.device, a.drive, a.task) != (b.device, b.drive,
                                                                     b.task) \
                or _differs(a.config, b.config):
            change.restart_reasons.append(f"axes.{name}: the axis changed (added, removed "
                                          f"or set otherwise): needs a restart")


def _type_text(v: Variable) -> str:
    shape = f"[{', '.join(str(n) for n in v.shape)}]" if v.shape else ""
    return f"{v.area.value} {v.iec_type.value}{shape}"


def _diff_variables(old: Project, new: Project, change: ChangeSet) -> None:
    vc = change.variables
    for name, var in old.variables.items():
        if name not in new.variables:
            vc.removed.append(name)
            _io_or_retained(var, f"variables.{name}: removed", change)
    for name, var in new.variables.items():
        before = old.variables.get(name)
        if before is None:
            vc.added.append(name)
            _io_or_retained(var, f"variables.{name}: added", change)
            continue
        if any(getattr(before, k) != getattr(var, k) for k in _TYPE_KEYS):
            vc.retyped[name] = {"from": _type_text(before), "to": _type_text(var)}
            _io_or_retained(before, f"variables.{name}: retyped from {_type_text(before)} "
                                    f"to {_type_text(var)}", change, also=var)
            continue
        keys = [k for k in _DECLARED_KEYS if _differs(getattr(before, k), getattr(var, k))]
        if before.retain != var.retain:
            keys.append("retain")
        if keys:
            vc.redeclared[name] = keys
            if var.area is not Area.MEMORY or "retain" in keys:
                _io_or_retained(var, f"variables.{name}: {', '.join(keys)} changed", change,
                                force=True)


def _io_or_retained(var: Variable, what: str, change: ChangeSet, also: Variable | None = None,
                    force: bool = False) -> None:
    """Refuse a change of an I/O or retained variable, saying why."""
    areas = {var.area} | ({also.area} if also is not None else set())
    if areas & {Area.INPUT, Area.OUTPUT}:
        change.restart_reasons.append(f"{what}: an I/O variable; the process image layout "
                                      f"the devices read and write is fixed at start: needs "
                                      f"a restart")
    elif var.retain or (also is not None and also.retain) or force:
        change.restart_reasons.append(f"{what}: a retained variable; the retain file's "
                                      f"items are fixed at start: needs a restart")


def code_of(cls: type) -> str:
    """What identifies a block class's code: an ST POU's generated text, else a digest
    of the compiled code of the Python class and its bases' methods (the source file
    may have changed since the class was made, so its text cannot tell)."""
    st_source = getattr(cls, "st_source", None)
    if isinstance(st_source, str) and st_source:
        return st_source
    digest = hashlib.sha256()
    for klass in cls.__mro__:
        if klass is object:
            continue
        digest.update(f"{klass.__module__}:{klass.__qualname__}".encode())
        for name, member in sorted(vars(klass).items()):
            code = getattr(member, "__code__", None)
            if code is not None:
                digest.update(name.encode())
                digest.update(marshal.dumps(code))
            elif isinstance(member, int | float | str | bool):
                digest.update(f"{name}={member!r}".encode())
    return f"{cls.__module__}:{cls.__qualname__} {digest.hexdigest()}"


def _diff_blocks(old: Project, new: Project, change: ChangeSet) -> None:
    bc = change.blocks
    bc.removed = [n for n in old.blocks if n not in new.blocks]
    bc.added = [n for n in new.blocks if n not in old.blocks]
    retained = {p for p in _retained_params(old)} ^ {p for p in _retained_params(new)}
    for item in sorted(retained):
        change.restart_reasons.append(f"plc.retain.parameters: {item} retained or no "
                                      f"longer: needs a restart")
    for name, spec in new.blocks.items():
        before = old.blocks.get(name)
        if before is None:
            continue
        if before.cls is not spec.cls:
            if code_of(before.cls) != code_of(spec.cls):
                bc.code_changed.append(name)
            else:
                bc.recompiled.append(name)
        params = {k: {"from": before.params.get(k), "to": spec.params.get(k)}
                  for k in sorted(set(before.params) | set(spec.params))
                  if _differs(before.params.get(k), spec.params.get(k))}
        if params:
            bc.params_changed[name] = params
        if _wiring(before) != _wiring(spec) or before.task != spec.task \
                or before.shapes != spec.shapes:
            bc.wiring_changed.append(name)


def _retained_params(project: Project) -> list[str]:
    from io_config.section_settings import RetainSettings

    return list(RetainSettings.from_project(project).parameters)


def _wiring(spec: BlockSpec) -> tuple[Any, ...]:
    return (repr(sorted(spec.inputs.items())), repr(sorted(spec.outputs.items())))


def _differs(a: Any, b: Any) -> bool:
    """Whether two values from YAML or specs differ (numpy arrays by value)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return not np.array_equal(np.asarray(a), np.asarray(b))
    try:
        return bool(a != b)
    except ValueError:  # a container of arrays
        return repr(a) != repr(b)


def _shown(value: Any) -> str:
    """A setting as the YAML would say it (``10``, not ``10.0``)."""
    return f"{value:g}" if isinstance(value, float) else repr(value)


def _plain(value: Any) -> Any:
    """Numpy values as lists and numbers, for JSON."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
