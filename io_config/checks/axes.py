"""The ``axes`` check: each axis names an existing CiA 402 drive, with sane settings.

An axis is ``drive: <device>.<drive>``; the drive must be one a device declares (its
role variables ``<device>.<drive>.<role>`` exist), of an enabled device, and no two
axes may share it. In ``csp`` the drive's target position must be declared (a CANopen
drive's PDO mapping without 0x607A is refused by the device check before this).
Limits must be finite and > 0, the software limits ordered, the scaling not 0. An
axis homed by its drive (``homing: {method: drive}``) needs a CANopen drive whose EDS
has the homing objects.
"""

from __future__ import annotations

import math
from typing import Any

from canopen.objectdictionary import ObjectDictionary

from io_config.checks.context import CheckContext
from io_config.project_specs import AxisSpec, DeviceSpec
from io_config.register_map_files import load_register_map
from runtime.drivers.canopen.object_dictionary import describe, find_variable, load_eds
from runtime.drivers.canopen.settings import DriveMode, DriveSettings, MasterSettings
from runtime.drivers.cia402.roles import DriveRole, drive_variable_name
from runtime.drivers.modbus.drive_homing import HOMING_OBJECTS as MODBUS_HOMING_OBJECTS
from runtime.drivers.modbus.drive_register_map import PP_OBJECTS as MODBUS_PP_OBJECTS
from runtime.drivers.modbus.drive_register_map import PV_OBJECTS as MODBUS_PV_OBJECTS
from runtime.errors import ConfigError, DriverError
from runtime.motion.axis_config import AxisConfig, DriveHoming, HomingMethod, OperatingMode
from runtime.motion.axis_status import axis_status_variables
from runtime.schema_walk import KeyPath

HOMING_OBJECTS = ((0x6060, 0), (0x6061, 0), (0x6098, 0), (0x6099, 1), (0x6099, 2),
                  (0x609A, 0), (0x607C, 0))
"""The objects a drive's own homing writes or reads (CiA 402 homing mode)."""
PROFILE_OBJECTS = ((0x6081, 0), (0x6083, 0), (0x6084, 0))
"""The profile objects an axis in profile position writes."""
VELOCITY_OBJECTS = ((0x6083, 0), (0x6084, 0), (0x60FF, 0))
"""The objects an axis in profile velocity writes."""

_POSITIVE_LIMITS = ("velocity", "acceleration", "deceleration", "jerk")


def check_axes(ctx: CheckContext) -> None:
    """Check every axis; add the good ones to ``ctx.axes``.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.devices`` and ``ctx.variables``.
    """
    owners: dict[tuple[str, str], str] = {}
    for name, spec in ctx.data.get("axes", {}).items():
        path: KeyPath = ("axes", name)
        if not isinstance(spec, dict) or not ctx.name_ok("axis", name, path):
            continue
        located = _drive_of(ctx, spec.get("drive"), (*path, "drive"))
        config = _config(ctx, spec, path)
        if located is None or config is None:
            continue
        if located in owners:
            ctx.diag.add((*path, "drive"), f"drive {'.'.join(located)!r} already belongs to "
                                           f"axis {owners[located]!r}; one axis per drive")
            continue
        owners[located] = name
        device, drive = located
        ctx.axes[name] = AxisSpec(name, device, drive, config, ctx.devices[device].task, path)
        for var in axis_status_variables(name, config.unit):
            ctx.add_variable(var, path)


def _drive_of(ctx: CheckContext, text: Any, path: KeyPath) -> tuple[str, str] | None:
    """(device, drive) of ``<device>.<drive>``, or None after reporting why not."""
    if not isinstance(text, str):
        return None  # the schema pass reported it
    # The longest device name that prefixes it: device names may hold dots too.
    device = max((d for d in ctx.devices if text.startswith(d + ".")), key=len, default=None)
    if device is None:
        known = ", ".join(sorted(ctx.devices)) or "(none)"
        ctx.diag.add(path, f"expected <device>.<drive> of an enabled device ({known}), "
                           f"found {text!r}")
        return None
    drive = text[len(device) + 1:]
    missing = [r for r in DriveRole
               if drive_variable_name(device, drive, r) not in ctx.variables]
    if DriveRole.STATUSWORD in missing:
        drives = _drives_of(ctx, device)
        ctx.diag.add(path, f"device {device!r} has no CiA 402 drive {drive!r} (its drives: "
                           f"{', '.join(drives) or 'none'})")
        return None
    if missing:
        names = ", ".join(drive_variable_name(device, drive, r) for r in missing)
        ctx.diag.add(path, f"the drive lacks what an axis needs: {names} not declared "
                           "(a csp axis needs the target position 0x607A mapped)")
        return None
    return device, drive


def _drives_of(ctx: CheckContext, device: str) -> list[str]:
    suffix = "." + DriveRole.STATUSWORD.value
    prefix = device + "."
    return sorted(v[len(prefix):-len(suffix)] for v in ctx.variables
                  if v.startswith(prefix) and v.endswith(suffix))


def _config(ctx: CheckContext, spec: dict[str, Any], path: KeyPath) -> AxisConfig | None:
    """The axis's settings, or None after reporting every problem."""
    n_before = len(ctx.diag.issues)
    limits = spec.get("limits")
    if not isinstance(limits, dict):
        return None  # the schema pass reported it
    for key in _POSITIVE_LIMITS:
        value = limits.get(key)
        if value is not None and not (math.isfinite(value) and value > 0.0):
            ctx.diag.add((*path, "limits", key), f"expected a finite number > 0, found {value}")
    low = limits.get("position_min", -math.inf)
    high = limits.get("position_max", math.inf)
    for key, value in (("position_min", low), ("position_max", high)):
        if key in limits and not math.isfinite(value):
            ctx.diag.add((*path, "limits", key), f"expected a finite number, found {value}")
    if not low < high and not (math.isnan(low) or math.isnan(high)):
        ctx.diag.add((*path, "limits", "position_max"),
                     f"expected a value above position_min ({low:g}), found {high:g}")
    cpu = spec.get("counts_per_unit")
    if cpu is not None and not (math.isfinite(cpu) and cpu != 0.0):
        ctx.diag.add((*path, "counts_per_unit"),
                     f"expected a finite number other than 0, found {cpu}")
    mode = spec.get("mode", OperatingMode.CSP.value)
    if mode in (OperatingMode.PP.value, OperatingMode.PV.value):
        _check_profile_mode(ctx, spec, (*path, "mode"), OperatingMode(mode))
    homing = _drive_homing(ctx, spec, path)
    if cpu is None:
        return None  # the schema pass reported it
    required = ("velocity", "acceleration", "jerk")
    if len(ctx.diag.issues) > n_before or any(k not in limits for k in required):
        return None
    return AxisConfig(
        counts_per_unit=float(cpu),
        velocity=float(limits["velocity"]),
        acceleration=float(limits["acceleration"]),
        deceleration=float(limits["deceleration"] if "deceleration" in limits
                           else limits["acceleration"]),
        jerk=float(limits["jerk"]),
        unit=str(spec.get("unit", "unit")),
        position_min=float(low),
        position_max=float(high),
        following_error_window=float(spec.get("following_error_window", 0.0)),
        feedback_delay_cycles=int(spec.get("feedback_delay_cycles", 1)),
        power_timeout_s=float(spec.get("power_timeout_ms", 2000.0)) * 1e-3,
        reset_timeout_s=float(spec.get("reset_timeout_ms", 1000.0)) * 1e-3,
        mode=OperatingMode(mode) if isinstance(mode, str) else OperatingMode.CSP,
        homing=HomingMethod.DRIVE if homing is not None else HomingMethod.SET_POSITION,
        drive_homing=homing or DriveHoming(),
    )


def _drive_homing(ctx: CheckContext, spec: dict[str, Any],
                  path: KeyPath) -> DriveHoming | None:
    """The drive's homing of ``homing: {method: drive}`` (None for set_position), after
    checking the speeds and that the drive can run it: a CANopen drive whose EDS has
    the homing objects. Problems are reported; the result is then unused."""
    raw = spec.get("homing") or {}
    if raw.get("method", HomingMethod.SET_POSITION.value) != HomingMethod.DRIVE.value:
        return None
    hpath = (*path, "homing")
    for key in ("switch_speed", "zero_speed", "acceleration"):
        value = raw.get(key)
        if value is not None and not (math.isfinite(value) and value > 0.0):
            ctx.diag.add((*hpath, key), f"expected a finite number > 0, found {value}")
    offset = raw.get("offset", 0.0)
    if not math.isfinite(offset):
        ctx.diag.add((*hpath, "offset"), f"expected a finite number, found {offset}")
    text = spec.get("drive")
    name, _, drive = text.partition(".") if isinstance(text, str) else ("", "", "")
    device = ctx.devices.get(name)
    if device is not None:
        problem = _drive_homing_support(device, drive)
        if problem is not None:
            ctx.diag.add((*hpath, "method"), problem)
    defaults = DriveHoming()
    return DriveHoming(int(raw.get("drive_method", defaults.drive_method)),
                       float(raw.get("switch_speed", defaults.switch_speed)),
                       float(raw.get("zero_speed", defaults.zero_speed)),
                       float(raw.get("acceleration", defaults.acceleration)),
                       float(offset))


def _check_profile_mode(ctx: CheckContext, spec: dict[str, Any], path: KeyPath,
                        mode: OperatingMode) -> None:
    """``mode: pp`` / ``pv`` needs a CANopen drive configured in the same mode whose EDS
    has the objects the axis writes."""
    text = spec.get("drive")
    name, _, drive = text.partition(".") if isinstance(text, str) else ("", "", "")
    device = ctx.devices.get(name)
    if device is None:
        return  # the drive check reports it
    if device.driver.kind == "modbus_drives":
        _check_modbus_profile_mode(ctx, device, drive, path, mode)
        return
    if device.driver.kind != "canopen":
        ctx.diag.add(path, f"mode {mode.value!r} runs on CANopen and Modbus drives only; "
                           f"device {name!r} is {device.driver.kind!r} (use mode: csp)")
        return
    node, od = _node_and_eds(device, drive)
    if node is None or od is None:
        return
    wanted = DriveMode.PP if mode is OperatingMode.PP else DriveMode.PV
    if node.mode is not wanted:
        kind = "profile position" if mode is OperatingMode.PP else "profile velocity"
        ctx.diag.add(path, f"mode {mode.value!r} needs the drive in {kind}: set "
                           f"devices.{name}.drives.{drive}.mode: {mode.value} (it is "
                           f"{node.mode.name.lower()!r})")
    objects = PROFILE_OBJECTS if mode is OperatingMode.PP else VELOCITY_OBJECTS
    missing = [describe(i, s) for i, s in objects if find_variable(od, i, s) is None]
    if missing:
        ctx.diag.add(path, f"the drive's EDS lacks what mode {mode.value!r} needs: "
                           f"{', '.join(missing)}")


def _check_modbus_profile_mode(ctx: CheckContext, device: DeviceSpec, drive: str,
                               path: KeyPath, mode: OperatingMode) -> None:
    """A Modbus drive in ``pp`` / ``pv``: the device in that mode, the drive's register
    map placing the objects the mode writes every cycle."""
    settings = device.settings
    if settings.get("mode", "csp") != mode.value:
        ctx.diag.add(path, f"mode {mode.value!r} needs the device in that mode: set "
                           f"devices.{device.name}.mode: {mode.value} (it is "
                           f"{settings.get('mode', 'csp')!r})")
    objects = _modbus_map_objects(device, drive)
    if objects is None:
        return
    wanted = MODBUS_PP_OBJECTS if mode is OperatingMode.PP else MODBUS_PV_OBJECTS
    missing = [o.value for o in wanted if o.value not in objects]
    if missing:
        ctx.diag.add(path, f"the drive's register map lacks what mode {mode.value!r} "
                           f"writes: {', '.join(missing)}")


def _modbus_map_objects(device: DeviceSpec, drive: str) -> dict[str, Any] | None:
    """The objects of a Modbus drive's register map (None: the device check reports
    why there are none)."""
    settings = device.settings
    spec = (settings.get("drives") or {}).get(drive) or {}
    raw = spec.get("register_map") or settings.get("register_map")
    if isinstance(raw, str):
        try:
            raw = load_register_map(raw)
        except (ConfigError, OSError, ValueError):
            return None
    objects = raw.get("objects") if isinstance(raw, dict) else None
    return objects if isinstance(objects, dict) else None


def _node_and_eds(device: DeviceSpec,
                  drive: str) -> tuple[DriveSettings | None, ObjectDictionary | None]:
    """The drive's parsed settings and its EDS, or (None, None) when another check
    reports why they cannot be had."""
    try:
        config = MasterSettings.from_settings(device.settings)
    except ConfigError:
        return None, None
    node = next((d for d in config.drives if d.name == drive), None)
    if node is None:
        return None, None
    try:
        return node, load_eds(node.eds, node.node_id)
    except DriverError:
        return None, None


def _drive_homing_support(device: DeviceSpec, drive: str) -> str | None:
    """Why ``drive`` of ``device`` cannot home by itself, or None."""
    if device.driver.kind == "modbus_drives":
        objects = _modbus_map_objects(device, drive)
        if objects is None:
            return None  # the device check reports the map
        missing = [o.value for o in MODBUS_HOMING_OBJECTS if o.value not in objects]
        if missing:
            return (f"the drive's register map lacks what its homing writes: "
                    f"{', '.join(missing)}")
        return None
    if device.driver.kind != "canopen":
        return (f"homing by the drive runs on CANopen and Modbus drives only; device "
                f"{device.name!r} is {device.driver.kind!r} (use method: set_position)")
    _, od = _node_and_eds(device, drive)
    if od is None:
        return None  # the device or the drive check reported why
    missing = [describe(i, s) for i, s in HOMING_OBJECTS if find_variable(od, i, s) is None]
    if missing:
        return (f"the drive's EDS lacks what its homing needs: {', '.join(missing)} "
                "(CiA 402 homing mode 6)")
    return None
