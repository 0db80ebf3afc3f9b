"""Load a project file: parse, override, validate everything, report all errors at once.

The result, :class:`Project`, holds checked specifications (variables, tasks, devices,
blocks); :mod:`io_config.builder` turns it into a running :class:`runtime.plc.Plc`.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.block_types import resolve_block_type
from io_config.diagnostics import Diagnostics, KeyPath, describe
from io_config.extends import load_with_extends
from io_config.limits import ImageBudget
from io_config.overrides import apply_overrides
from io_config.params_file import ParamsFile, expectation, file_issue, read_params_file
from io_config.project_schema import DEVICE_COMMON, top_level
from io_config.schema_check import check
from io_config.value_checks import non_finite_issue, range_issue
from runtime.address import Area, parse_address
from runtime.drivers.base import Driver
from runtime.drivers.registry import load_driver_class
from runtime.errors import ConfigError, PlcError
from runtime.function_block import FunctionBlock, Port
from runtime.iec_types import IecType, parse_type
from runtime.process_image import Variable
from runtime.schema import MapOf, Record

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_AREAS = {"input": Area.INPUT, "output": Area.OUTPUT, "memory": Area.MEMORY}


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
    """

    path: Path
    data: dict[str, Any]
    variables: dict[str, Variable]
    tasks: dict[str, TaskSpec]
    devices: dict[str, DeviceSpec]
    blocks: dict[str, BlockSpec]
    diagnostics: Diagnostics
    sections_given: frozenset[str] = frozenset()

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
    data = check(top_level(extra_sections), raw, (), diag, p.parent)
    if not isinstance(data, dict):
        diag.raise_if_any()
        raise ConfigError([f"{p}:1:1: <root>: expected a mapping of sections"])
    project = _Checker(p, data, diag).run()
    diag.raise_if_any()
    project.sections_given = frozenset(k for k, v in raw.items() if v is not None)
    return project


class _Checker:
    """Semantic checks across sections, after the schema pass."""

    def __init__(self, path: Path, data: dict[str, Any], diag: Diagnostics) -> None:
        self.path = path
        self.data = data
        self.diag = diag
        self.variables: dict[str, Variable] = {}
        self.var_paths: dict[str, KeyPath] = {}
        self.tasks: dict[str, TaskSpec] = {}
        self.devices: dict[str, DeviceSpec] = {}
        self.blocks: dict[str, BlockSpec] = {}
        self.budget = ImageBudget.from_plc_section(data.get("plc", {}))

    def run(self) -> Project:
        self._tasks()
        self._variables()
        self._devices()
        self._addresses()
        self._blocks()
        self._task_block_lists()
        self._trace()
        self._retain()
        return Project(self.path, self.data, self.variables, self.tasks, self.devices,
                       self.blocks, self.diag)

    # -- tasks ------------------------------------------------------------------

    def _tasks(self) -> None:
        base_ms = self.data.get("plc", {}).get("base_tick_ms", 1.0)
        for name, t in self.data.get("tasks", {}).items():
            path = ("tasks", name)
            if not _NAME.match(name):
                self.diag.add(path, f"expected a task name of {_doc()}, found {name!r}")
            interval = t.get("interval_ms", 10.0)
            if not (_positive(interval) and _positive(base_ms)):
                self.tasks[name] = TaskSpec(name, t)
                continue  # the schema pass reported it
            ratio = interval / base_ms
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
                self.diag.add((*path, "interval_ms"),
                              f"expected a multiple of the base tick {base_ms:g} ms, "
                              f"found {interval:g} ms")
            t.setdefault("watchdog_ms", interval)
            self.tasks[name] = TaskSpec(name, t)

    def _default_task(self, path: KeyPath, given: str | None) -> str:
        if given is None:
            return next(iter(self.tasks), "")
        if given not in self.tasks:
            self.diag.add((*path, "task"),
                          f"expected one of the tasks {sorted(self.tasks)}, found {given!r}")
        return given

    # -- variables --------------------------------------------------------------

    def _add_variable(self, var: Variable, path: KeyPath) -> None:
        if var.name in self.variables:
            first = self.var_paths[var.name]
            loc = self.diag.locate(first)
            self.diag.add(path, f"duplicate variable name {var.name!r} "
                                f"(first declared at {loc.file}:{loc.line})")
            return
        self.variables[var.name] = var
        self.var_paths[var.name] = path

    def _variables(self) -> None:
        for name, spec in self.data.get("variables", {}).items():
            path = ("variables", name)
            if not _NAME.match(name):
                self.diag.add(path, f"expected a variable name of {_doc()}, found {name!r}")
                continue
            if "type" not in spec:
                continue  # reported by the schema pass
            try:
                iec_type, shape = parse_type(str(spec.get("type", "")))
            except ValueError as err:
                self.diag.add((*path, "type"), str(err))
                continue
            too_big = self.budget.take(iec_type, shape)
            if too_big is not None:
                self.diag.add((*path, "type"), too_big)
                continue
            area = _AREAS[spec.get("area", "memory")]
            address = None
            if "address" in spec:
                try:
                    address = parse_address(spec["address"])
                except ValueError as err:
                    self.diag.add((*path, "address"), str(err))
                else:
                    if address.area is not area:
                        self.diag.add((*path, "address"),
                                      f"expected an address in the {area.name.lower()} area "
                                      f"(%{area.value}...), found {spec['address']!r}")
            values: dict[str, Any] = {}
            for key in ("initial", "safe_value"):
                if key in spec and spec[key] is not None:
                    try:
                        values[key] = _typed_value(iec_type, shape, spec[key])
                    except ValueError as err:
                        self.diag.add((*path, key), str(err))
            lo, hi = spec.get("min"), spec.get("max")
            if lo is not None and hi is not None and lo > hi:
                self.diag.add((*path, "min"), f"expected min <= max, found {lo} > {hi}")
                lo = hi = None
            for key in list(values):
                problem = (non_finite_issue(iec_type, values[key])
                           or range_issue(values[key], lo, hi))
                if problem is not None:
                    self.diag.add((*path, key), problem)
                    del values[key]
            if "safe_value" in values and area is not Area.OUTPUT:
                self.diag.add((*path, "safe_value"),
                              "expected safe_value only on output variables")
            var = Variable(name, area, iec_type, shape, values.get("initial"),
                           address=address, unit=spec.get("unit", ""), minimum=lo,
                           maximum=hi, writable=bool(spec.get("writable", False)),
                           description=spec.get("description", ""),
                           safe_value=values.get("safe_value"),
                           retain=bool(spec.get("retain", False)))
            self._add_variable(var, path)

    def _addresses(self) -> None:
        seen: list[tuple[Variable, KeyPath]] = []
        for name, var in self.variables.items():
            if var.address is None:
                continue
            if var.address.size_bits != var.iec_type.size_bits:
                self.diag.add((*self.var_paths[name], "address"),
                              f"expected a {var.iec_type.size_bits}-bit address for "
                              f"{var.iec_type.value}, found {var.address}")
            count = var.shape[0] if var.shape else 1
            for other, opath in seen:
                assert other.address is not None
                ocount = other.shape[0] if other.shape else 1
                if var.address.overlaps(other.address, count, ocount):
                    loc = self.diag.locate(opath)
                    self.diag.add((*self.var_paths[name], "address"),
                                  f"address {var.address} overlaps {other.address} of "
                                  f"{other.name} ({loc.file}:{loc.line})")
            seen.append((var, self.var_paths[name]))

    # -- devices ----------------------------------------------------------------

    def _devices(self) -> None:
        for name, raw in self.data.get("devices", {}).items():
            path = ("devices", name)
            if not isinstance(raw, dict):
                self.diag.add(path, f"expected a device mapping, found {describe(raw)}")
                continue
            if not _NAME.match(name):
                self.diag.add(path, f"expected a device name of {_doc()}, found {name!r}")
                continue
            if raw.get("enabled", True) is False:
                continue
            driver_name = raw.get("driver")
            if not isinstance(driver_name, str):
                self.diag.add(path if driver_name is None else (*path, "driver"),
                              "missing required key 'driver'" if driver_name is None
                              else f"expected a driver name, found {describe(driver_name)}")
                continue
            try:
                cls = load_driver_class(driver_name)
            except ConfigError as err:
                self.diag.add((*path, "driver"), "; ".join(err.issues))
                continue
            own = {k: v for k, v in raw.items() if k not in DEVICE_COMMON}
            resolver = _FILE_RESOLVERS.get(cls.kind)
            if resolver is not None:
                try:
                    own = resolver(own, self.path.parent)
                except ConfigError as err:
                    for issue in err.issues:
                        self.diag.add(path, issue)
                    continue
            settings = check(cls.settings_schema, own, path, self.diag, self.path.parent)
            task = self._default_task(path, raw.get("task"))
            n_before = len(self.diag.issues)
            for sub, message in cls.check_settings(settings):
                self.diag.add((*path, *_split(sub)), message)
            if len(self.diag.issues) > n_before:
                continue
            try:
                declared = cls.declare_variables(name, settings)
            except (PlcError, ValueError, KeyError, TypeError) as err:
                self.diag.add(path, f"cannot declare the device's variables: {err}")
                continue
            for var in declared:
                too_big = self.budget.take(var.iec_type, var.shape)
                if too_big is not None:
                    self.diag.add(path, f"{var.name}: {too_big}")
                    continue
                self._add_variable(var, path)
            self.devices[name] = DeviceSpec(name, cls, settings, task, path)
            if task in self.tasks:
                self.tasks[task].devices.append(name)

    # -- blocks -----------------------------------------------------------------

    def _st_sources(self) -> list[Path]:
        """The files of ``st_sources`` (globs relative to the project file), sorted."""
        files: list[Path] = []
        for i, pattern in enumerate(self.data.get("st_sources", []) or []):
            base = self.path.parent
            hits = sorted(base.glob(pattern)) if not Path(pattern).is_absolute() else sorted(
                Path(pattern).parent.glob(Path(pattern).name))
            if not hits:
                self.diag.add(("st_sources", i), f"no ST file matches {pattern!r}")
            files.extend(h for h in hits if h not in files)
        return files

    def _blocks(self) -> None:
        from io_config.structured_text.errors import StCompileError
        from io_config.structured_text.st_library import load_library

        writers: dict[str, KeyPath] = {}
        st_files = self._st_sources()
        st_broken = False
        if st_files:
            try:
                load_library(st_files)
            except StCompileError as err:
                self.diag.issues.extend(err.issues)
                st_broken = True
        for name, spec in self.data.get("blocks", {}).items():
            path = ("blocks", name)
            if not _NAME.match(name):
                self.diag.add(path, f"expected a block name of {_doc()}, found {name!r}")
                continue
            if "type" not in spec:
                continue  # reported by the schema pass
            try:
                cls = resolve_block_type(spec.get("type", ""), self.path.parent,
                                         [] if st_broken else st_files)
            except ValueError as err:
                if not st_broken:
                    self.diag.add((*path, "type"), str(err))
                continue
            except StCompileError as err:
                self.diag.issues.extend(err.issues)
                continue
            task = self._default_task(path, spec.get("task"))
            params = self._params(cls, spec, path)
            inputs, in_shapes = self._wires(cls, spec.get("inputs", {}), "input", path)
            outputs, out_shapes = self._wires(cls, spec.get("outputs", {}), "output", path)
            for port, wire in outputs.items():
                for vname in wire.names:
                    var = self.variables.get(vname)
                    if var is not None and var.area is Area.INPUT:
                        self.diag.add((*path, "outputs", port),
                                      f"expected a memory or output variable, found the "
                                      f"input {vname!r} (inputs are written by devices)")
                    if vname in writers:
                        loc = self.diag.locate(writers[vname])
                        self.diag.add((*path, "outputs", port),
                                      f"{vname!r} already has a writer "
                                      f"({'.'.join(map(str, writers[vname]))} at "
                                      f"{loc.file}:{loc.line}); one writer per variable")
                    else:
                        writers[vname] = (*path, "outputs", port)
            shapes = {**in_shapes, **out_shapes}
            try:
                cls(name, params, shapes)
            except (ValueError, TypeError, PlcError) as err:
                self.diag.add((*path, "params"), f"block cannot be created: {err}")
                continue
            self.blocks[name] = BlockSpec(name, cls, params, shapes, inputs, outputs, task, path)

    def _params(self, cls: type[FunctionBlock], spec: dict[str, Any],
                path: KeyPath) -> dict[str, Any]:
        declared = cls.ports_of("param")
        loaded = ParamsFile()
        files = spec.get("params_file")
        # One file or a list (a baseline and a calibration): later files win.
        for i, file in enumerate([files] if isinstance(files, str) else files or []):
            where: KeyPath = ((*path, "params_file") if isinstance(files, str)
                              else (*path, "params_file", i))
            one = read_params_file(file, where, self.diag)
            loaded.values.update(one.values)
            loaded.marks.update(one.marks)
        given = spec.get("params", {})
        out: dict[str, Any] = {}
        for key, value in {**loaded.values, **given}.items():
            source = loaded if key not in given else None  # a file's text is never quoted
            if key not in declared:
                self._param_issue(path, key, source,
                                  f"unknown parameter of {cls.__name__}; expected one of: "
                                  f"{', '.join(sorted(declared)) or '(none)'}")
                continue
            try:
                checked = declared[key].check(value)
            except (ValueError, TypeError) as err:
                self._param_issue(path, key, source, str(err) if source is None
                                  else expectation(declared[key], value))
                continue
            problem = non_finite_issue(declared[key].iec_type, checked)
            if problem is not None:
                self._param_issue(path, key, source, problem)
                continue
            out[key] = checked
        for key, port in declared.items():
            if port.required and key not in out:
                self.diag.add((*path, "params"), f"missing required parameter {key!r}")
        return out

    def _param_issue(self, path: KeyPath, key: str, source: ParamsFile | None,
                     message: str) -> None:
        """A parameter problem at the project's ``params.KEY``, or at the key's place in
        the ``params_file`` it came from (``source``)."""
        if source is None:
            self.diag.add((*path, "params", key), message)
        else:
            file_issue(source, key, (*path, "params_file"), message, self.diag)

    def _wires(self, cls: type[FunctionBlock], wiring: dict[str, Any], kind: str,
               path: KeyPath) -> tuple[dict[str, Wire], dict[str, tuple[int, ...]]]:
        ports = cls.ports_of(kind)
        wires: dict[str, Wire] = {}
        shapes: dict[str, tuple[int, ...]] = {}
        for port_name, target in wiring.items():
            wpath = (*path, f"{kind}s", port_name)
            port = ports.get(port_name)
            if port is None:
                self.diag.add(wpath, f"unknown {kind} of {cls.__name__}; expected one of: "
                                     f"{', '.join(sorted(ports)) or '(none)'}")
                continue
            wire = self._wire(port, target, kind, wpath)
            if wire is None:
                continue
            wires[port_name] = wire
            if port.shape is None:
                if wire.gather:
                    shapes[port_name] = (len(wire.names),)
                elif wire.names:
                    shapes[port_name] = self.variables[wire.names[0]].shape
        return wires, shapes

    def _wire(self, port: Port[Any], target: Any, kind: str, path: KeyPath) -> Wire | None:
        if isinstance(target, str) and target.upper().startswith("NOT "):
            if kind != "input" or port.iec_type is not IecType.BOOL or port.shape != ():
                self.diag.add(path, "expected NOT only on a scalar BOOL input")
                return None
            inner = self._wire(port, target[4:].strip(), kind, path)
            return Wire(inner.names, negate=True) if inner else None
        if isinstance(target, str):
            var = self._known(target, path)
            if var is None:
                return None
            if not self._compatible(port, var, path):
                return None
            if port.shape is None and not var.shape:
                self.diag.add(path, f"expected an array variable, found the scalar {target!r}")
                return None
            if port.shape and var.shape != port.shape:
                self.diag.add(path, f"expected a variable of shape {port.shape}, found "
                                    f"{target!r} of shape {var.shape or 'scalar'}")
                return None
            if port.shape == () and var.shape:
                self.diag.add(path, f"expected a scalar variable, found the array {target!r}")
                return None
            return Wire((target,))
        if isinstance(target, list) and target and all(isinstance(t, str) for t in target):
            if port.shape == ():
                self.diag.add(path, "expected one variable for a scalar port, found a list")
                return None
            if port.shape and len(target) != port.shape[0]:
                self.diag.add(path, f"expected {port.shape[0]} variables, found {len(target)}")
                return None
            ok = True
            for i, name in enumerate(target):
                var = self._known(name, (*path, i))
                if var is None or not self._compatible(port, var, (*path, i)):
                    ok = False
                elif var.shape:
                    self.diag.add((*path, i), f"expected scalar variables to gather, found "
                                              f"the array {name!r}")
                    ok = False
            return Wire(tuple(target), gather=True) if ok else None
        if kind == "input" and isinstance(target, (bool, int, float, list)):
            try:
                value = port.check(target)
            except (ValueError, TypeError) as err:
                self.diag.add(path, f"constant: {err}")
                return None
            problem = non_finite_issue(port.iec_type, value)
            if problem is not None:
                self.diag.add(path, f"constant: {problem}")
                return None
            return Wire((), constant=value)
        self.diag.add(path, f"expected a variable name{' or a constant' if kind == 'input' else ''}"
                            f", found {describe(target)}")
        return None

    def _known(self, name: str, path: KeyPath) -> Variable | None:
        var = self.variables.get(name)
        if var is None:
            close = [v for v in self.variables if v.split(".")[-1] == name.split(".")[-1]]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.diag.add(path, f"unknown variable {name!r}{hint}")
        return var

    def _compatible(self, port: Port[Any], var: Variable, path: KeyPath) -> bool:
        if _family(port.iec_type) != _family(var.iec_type):
            self.diag.add(path, f"expected a {port.iec_type.value} variable, found "
                                f"{var.name!r} of type {var.iec_type.value}")
            return False
        return True

    # -- cross checks -----------------------------------------------------------

    def _task_block_lists(self) -> None:
        listed: dict[str, str] = {}
        for tname, task in self.tasks.items():
            order = task.settings.get("blocks")
            path = ("tasks", tname, "blocks")
            if order is None:
                continue
            for i, bname in enumerate(order):
                if bname not in self.data.get("blocks", {}):
                    self.diag.add((*path, i), f"unknown block {bname!r}")
                elif bname in listed:
                    self.diag.add((*path, i), f"block {bname!r} is already listed in task "
                                              f"{listed[bname]!r}")
                else:
                    listed[bname] = tname
        for bname, block in self.blocks.items():
            owner = listed.get(bname)
            if owner is not None:
                if "task" in self.data["blocks"][bname] and block.task != owner:
                    self.diag.add((*block.path, "task"),
                                  f"block is listed in task {owner!r}, found task {block.task!r}")
                block.task = owner
        for tname, task in self.tasks.items():
            order = task.settings.get("blocks")
            if order is not None:
                task.blocks = [b for b in order if b in self.blocks]
            task.blocks += [b for b, spec in self.blocks.items()
                            if spec.task == tname and b not in task.blocks
                            and b not in listed]

    def _trace(self) -> None:
        trace = self.data.get("trace")
        if not trace:
            return
        for i, name in enumerate(trace.get("variables", [])):
            if name not in self.variables:
                self._known(name, ("trace", "variables", i))
        if "task" in trace:
            self._default_task(("trace",), trace["task"])
        target = trace.get("path")
        if isinstance(target, str) and target:
            # The run creates the file (relative to the working folder); a missing or
            # read-only folder would stop it at start.
            folder = Path(target).parent
            if not folder.is_dir() or not os.access(folder, os.W_OK):
                self.diag.add(("trace", "path"), f"expected a file in an existing, writable "
                                                 f"folder, found {target!r}")


    def _retain(self) -> None:
        retain = self.data.get("plc", {}).get("retain") or {}
        path = ("plc", "retain")
        retained = [n for n, v in self.variables.items() if v.retain]
        if (retained or retain.get("parameters")) and not retain.get("file"):
            first = (*self.var_paths[retained[0]], "retain") if retained else path
            self.diag.add(first, "retained values need a file: set plc.retain.file")
        for i, name in enumerate(retain.get("parameters", [])):
            bname, _, pname = str(name).rpartition(".")
            spec = self.blocks.get(bname)
            if spec is None or pname not in spec.cls.ports_of("param"):
                self.diag.add((*path, "parameters", i),
                              f"expected a block parameter BLOCK.PARAM, found {name!r}")


def _resolve_register_maps(settings: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    from io_config.register_maps import resolve_register_maps

    return resolve_register_maps(settings, base_dir)


_FILE_RESOLVERS = {"modbus_drives": _resolve_register_maps}
"""Drivers whose settings name files that the loader reads in (the runtime reads no
YAML): register maps of Modbus drives."""


def _positive(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0


def _family(t: IecType) -> str:
    if t is IecType.BOOL:
        return "bool"
    if t is IecType.STRING:
        return "string"
    return "real" if t.is_real else "integer" if t.is_integer else "other"


def _typed_value(iec_type: IecType, shape: tuple[int, ...], value: Any) -> Any:
    if shape:
        if isinstance(value, list):
            if len(value) != shape[0]:
                raise ValueError(f"expected {shape[0]} values, found {len(value)}")
            return [iec_type.coerce(v) for v in value]
        return [iec_type.coerce(value)] * shape[0]
    return iec_type.coerce(value)


def _split(sub: str) -> KeyPath:
    from io_config.overrides import parse_key_path

    try:
        return parse_key_path(sub) if sub else ()
    except ValueError:
        return (sub,)


def _doc() -> str:
    return "letters, digits and '_' separated by '.'"
