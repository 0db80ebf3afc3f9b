"""The ``devices`` check: driver, its settings and the variables the device declares.

A device's settings beyond the common ones (``driver``, ``task``, ...) are checked
against its driver's ``settings_schema`` and ``check_settings``; files they name (the
register maps of Modbus drives) are read in here, as the runtime reads no YAML.
"""

from __future__ import annotations

import functools
from pathlib import Path

from io_config.checks.context import CheckContext
from io_config.named_files import resolve_named_files
from io_config.overrides import parse_key_path
from io_config.project_schema import DEVICE, DEVICE_COMMON, default_of
from io_config.project_specs import DeviceSpec
from runtime.drivers.registry import load_driver_class
from runtime.errors import ConfigError, PlcError
from runtime.schema_walk import KeyPath, describe, walk


def check_devices(ctx: CheckContext) -> None:
    """Check every enabled device; add it to ``ctx.devices`` and its variables.

    A device joins its task's device list. Its variables are added only when its
    settings have no problem, as a driver declares them from its settings.

    Parameters
    ----------
    ctx
        The shared check state; reads ``ctx.tasks``, takes from ``ctx.budget`` and
        fills ``ctx.variables`` and ``ctx.devices``.
    """
    for name, raw in ctx.data.get("devices", {}).items():
        path = ("devices", name)
        if not isinstance(raw, dict):
            ctx.diag.add(path, f"expected a device mapping, found {describe(raw)}")
            continue
        if not ctx.name_ok("device", name, path):
            continue
        if raw.get("enabled", default_of(DEVICE, "enabled")) is False:
            continue
        driver_name = raw.get("driver")
        if not isinstance(driver_name, str):
            ctx.diag.add(path if driver_name is None else (*path, "driver"),
                         "missing required key 'driver'" if driver_name is None
                         else f"expected a driver name, found {describe(driver_name)}")
            continue
        try:
            cls = load_driver_class(driver_name)
        except ConfigError as err:
            ctx.diag.add((*path, "driver"), "; ".join(err.issues))
            continue
        own = {k: v for k, v in raw.items() if k not in DEVICE_COMMON}
        if cls.named_files:
            try:
                own = resolve_named_files(own, cls.named_files,
                                          functools.partial(_folder_below, ctx, path))
            except ConfigError as err:
                for issue in err.issues:
                    ctx.diag.add(path, issue)
                continue
        settings = walk(cls.settings_schema, own, path, ctx.diag, ctx.base_dir)
        task = ctx.task_of(path, raw.get("task"))
        n_before = len(ctx.diag.issues)
        for sub, message in cls.check_settings(settings):
            ctx.diag.add((*path, *_split(sub)), message)
        if len(ctx.diag.issues) > n_before:
            continue
        try:
            declared = cls.declare_variables(name, settings)
        except (PlcError, ValueError, KeyError, TypeError) as err:
            ctx.diag.add(path, f"cannot declare the device's variables: {err}")
            continue
        for var in declared:
            too_big = ctx.budget.take(var.iec_type, var.shape)
            if too_big is not None:
                ctx.diag.add(path, f"{var.name}: {too_big}")
                continue
            ctx.add_variable(var, path)
        ctx.devices[name] = DeviceSpec(name, cls, settings, task, path)
        if task in ctx.tasks:
            ctx.tasks[task].devices.append(name)


def _split(sub: str) -> KeyPath:
    """A driver's ``check_settings`` key path as parts; an unparsable one as one key."""
    try:
        return parse_key_path(sub) if sub else ()
    except ValueError:
        return (sub,)


def _folder_below(ctx: CheckContext, device: KeyPath, sub: KeyPath) -> Path:
    """The folder a relative file name at ``sub`` of a device's settings is relative to."""
    return ctx.folder_of((*device, *sub))
