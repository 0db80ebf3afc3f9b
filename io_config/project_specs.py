"""The checked specifications a project is made of: tasks, devices, wires, blocks, axes.

The section checks of :mod:`io_config.checks` build them; :mod:`io_config.project`
re-exports them with :class:`~io_config.project.Project`, which is where the rest of
the code imports them from. They live apart so the checks need not import the loader
that runs them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from runtime.drivers.base import Driver
from runtime.function_block import FunctionBlock
from runtime.motion.axis_config import AxisConfig
from runtime.schema_walk import KeyPath


@dataclass
class TaskSpec:
    """A checked task: settings, its devices and blocks in order."""

    name: str
    settings: dict[str, Any]
    devices: list[str] = field(default_factory=list)
    blocks: list[str] = field(default_factory=list)


@dataclass
class DeviceSpec:
    """A checked device: its driver class and driver settings."""

    name: str
    driver: type[Driver]
    settings: dict[str, Any]
    task: str
    path: KeyPath


@dataclass
class Wire:
    """What a port is wired to: variable names (several for a gathered array) or a constant."""

    names: tuple[str, ...] = ()
    constant: Any = None
    gather: bool = False
    negate: bool = False


@dataclass
class BlockSpec:
    """A checked block instance."""

    name: str
    cls: type[FunctionBlock]
    params: dict[str, Any]
    shapes: dict[str, tuple[int, ...]]
    inputs: dict[str, Wire]
    outputs: dict[str, Wire]
    task: str
    path: KeyPath


@dataclass
class AxisSpec:
    """A checked axis: the drive it moves (``device``.``drive``) and its settings."""

    name: str
    device: str
    drive: str
    config: AxisConfig
    task: str
    path: KeyPath
