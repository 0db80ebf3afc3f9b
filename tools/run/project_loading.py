"""Load a project with the sections owned by the tools layer checked too."""

from __future__ import annotations

import difflib
from typing import Any

from io_config.project import Project, load_project
from runtime.schema import MapOf, Record


def extra_sections() -> dict[str, MapOf | Record]:
    """Schemas of the sections owned by other layers: ``simulation``,
    ``device_simulation``, ``hmi``, ``opcua`` and ``modbus_server``."""
    from hmi.modbus.server import MODBUS_SERVER_SCHEMA
    from hmi.opcua.settings import OPCUA_SCHEMA
    from hmi.web.layout import HMI_LAYOUT_SCHEMA
    from tools.simulation.schema import DEVICE_SIMULATION_SCHEMA, SIMULATION_SCHEMA

    return {"simulation": SIMULATION_SCHEMA, "device_simulation": DEVICE_SIMULATION_SCHEMA,
            "hmi": HMI_LAYOUT_SCHEMA, "opcua": OPCUA_SCHEMA,
            "modbus_server": MODBUS_SERVER_SCHEMA}


def load(config: str, overrides: list[str] | None = None) -> Project:
    """Read and check a project file, every section included.

    Raises
    ------
    runtime.errors.ConfigError
        With every problem, ``FILE:LINE:COL: key.path: message``.
    """
    project = load_project(config, overrides, extra_sections())
    _check_modbus_server(project)
    return project


def check_startable(project: Project) -> None:
    """Build what ``plc run`` builds before it opens a device, and drop it.

    The simulation (when the project has a ``simulation`` or ``device_simulation``
    section, :func:`tools.simulation.project_simulation.simulation_of`) and the PLC
    with its drivers and blocks are constructed, which does no I/O, so that the
    problems only construction finds are ``plc validate`` errors too.

    Raises
    ------
    runtime.errors.ConfigError
        As ``plc run`` would raise it.
    """
    from io_config.builder import build_plc
    from runtime.clock import VirtualClock
    from tools.simulation.project_simulation import simulation_of

    clock = VirtualClock()
    simulation_of(project, clock)
    plc = build_plc(project, clock)
    check_hmi_names(project, plc.variable_info())


def check_hmi_names(project: Project, known: dict[str, Any]) -> None:
    """Every variable the ``hmi`` section's views name against the built PLC's variables
    and block parameters (what the page would otherwise list as missing), FILE:LINE:COL."""
    from hmi.web.layout import HmiLayout, trend_base_name

    section = project.section("hmi")
    if not section:
        return
    missing = set(HmiLayout.from_dict(section).missing_names(known))
    if not missing:
        return
    close = sorted(known)

    def visit(value: Any, path: tuple[str | int, ...]) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                visit(item, (*path, key))
        elif isinstance(value, list):
            for i, item in enumerate(value):
                visit(item, (*path, i))
        elif isinstance(value, str) and trend_base_name(value) in missing:
            name = trend_base_name(value)
            hint = difflib.get_close_matches(name, close, n=3)
            also = f" (did you mean {', '.join(hint)}?)" if hint else ""
            project.diagnostics.add(path, f"no variable or block parameter '{name}'{also}")

    visit(section, ("hmi",))
    project.diagnostics.raise_if_any()


def _check_modbus_server(project: Project) -> None:
    """The ``modbus_server`` entries against the project's variables (FILE:LINE:COL)."""
    from hmi.modbus.server import build_entries

    section = project.section("modbus_server")
    if not section:
        return
    info = {name: {"type": v.iec_type.value, "shape": list(v.shape), "writable": v.writable}
            for name, v in project.variables.items()}
    _, issues = build_entries(section, info)
    for path, message in issues:
        project.diagnostics.add(path, message)
    project.diagnostics.raise_if_any()
