"""Load a project with the sections owned by the tools layer checked too."""

from __future__ import annotations

from io_config.project import Project, load_project
from runtime.schema import MapOf, Record


def extra_sections() -> dict[str, MapOf | Record]:
    """Schemas of the ``simulation``, ``device_simulation`` and ``hmi`` sections."""
    from hmi.layout import HMI_LAYOUT_SCHEMA
    from tools.device_simulation import DEVICE_SIMULATION_SCHEMA
    from tools.simulation_schema import SIMULATION_SCHEMA

    return {"simulation": SIMULATION_SCHEMA, "device_simulation": DEVICE_SIMULATION_SCHEMA,
            "hmi": HMI_LAYOUT_SCHEMA}


def load(config: str, overrides: list[str] | None = None) -> Project:
    """Read and check a project file, every section included.

    Raises
    ------
    runtime.errors.ConfigError
        With every problem, ``FILE:LINE:COL: key.path: message``.
    """
    return load_project(config, overrides, extra_sections())
