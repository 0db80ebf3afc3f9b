"""Driver lookup by name, like python-can's interface table.

Built-in drivers are listed here by module path and imported only when a project
selects them, so that importing the runtime registers nothing and loads no fieldbus
library. A project may also name its own driver as ``package.module:ClassName``.
"""

from __future__ import annotations

import importlib

from runtime.drivers.base import Driver
from runtime.errors import ConfigError
from runtime.import_path import import_attribute

BUILTIN_DRIVERS: dict[str, tuple[str, str]] = {
    "canopen": ("runtime.drivers.canopen.master", "CanopenMaster"),
    "modbus": ("runtime.drivers.modbus.device", "ModbusDevice"),
    "modbus_ai": ("runtime.drivers.modbus.analog_input", "ModbusAnalogInput"),
    "modbus_drives": ("runtime.drivers.modbus.drive", "ModbusDrives"),
}


def driver_names() -> list[str]:
    """Names a project can use in ``driver:``."""
    return sorted(BUILTIN_DRIVERS)


def load_driver_class(name: str) -> type[Driver]:
    """Return the driver class for a built-in name or a ``module:Class`` path.

    Raises
    ------
    ConfigError
        When the name is unknown or the class is not a :class:`Driver`.
    """
    if name in BUILTIN_DRIVERS:
        module_name, class_name = BUILTIN_DRIVERS[name]
        cls = getattr(importlib.import_module(module_name), class_name)
    elif ":" in name:
        try:
            cls = import_attribute(name)
        except ValueError as err:
            raise ConfigError([f"cannot import driver {name!r}: {err}"]) from None
    else:
        raise ConfigError([f"unknown driver {name!r}; expected one of {driver_names()} "
                           "or 'package.module:ClassName'"])
    if not (isinstance(cls, type) and issubclass(cls, Driver)):
        raise ConfigError([f"driver {name!r} is not a runtime.drivers.base.Driver subclass"])
    return cls
