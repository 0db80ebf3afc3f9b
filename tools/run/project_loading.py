"""Load a project with the sections owned by the tools layer checked too."""

from __future__ import annotations

from io_config.project import Project, load_project
from runtime.schema import MapOf, Record


def extra_sections() -> dict[str, MapOf | Record]:
    """Schemas of the sections owned by other layers: ``simulation``,
    ``device_simulation``, ``hmi``, ``opcua`` and ``modbus_server``."""
    from hmi.modbus.server import MODBUS_SERVER_SCHEMA
    from hmi.opcua.settings import OPCUA_SCHEMA
    from hmi.web.layout import HMI_LAYOUT_SCHEMA
    from tools.simulation.device_simulation import DEVICE_SIMULATION_SCHEMA
    from tools.simulation.schema import SIMULATION_SCHEMA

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
    build_plc(project, clock)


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
