"""How a project's ``register_map:`` is found and read: a shipped map of a Modbus CiA 402
drive by name (the data files in ``io_config/register_maps/``) or a file by path."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from io_config.diagnostics import Diagnostics
from io_config.yaml_source import load_yaml_file
from runtime.errors import ConfigError

MAPS_DIR = Path(__file__).resolve().parent / "register_maps"
"""Folder of the shipped ``*.yaml`` maps."""


def shipped_map_names() -> list[str]:
    """Names of the shipped maps (file stems)."""
    return sorted(p.stem for p in MAPS_DIR.glob("*.yaml"))


def register_map_path(name_or_path: str, base_dir: Path | None = None) -> Path:
    """The file a project's ``register_map:`` text refers to.

    A bare name (``generic_cia402``) is a shipped map; anything with a slash or a
    ``.yaml`` suffix is a path, relative to ``base_dir`` (the project's folder).

    Raises
    ------
    ConfigError
        When no such map exists, naming the shipped ones.
    """
    text = name_or_path.strip()
    if "/" not in text and not text.endswith((".yaml", ".yml")):
        path = MAPS_DIR / f"{text}.yaml"
    else:
        path = Path(text)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
    if not path.is_file():
        raise ConfigError(
            [f"register map {name_or_path!r} not found; shipped maps: {shipped_map_names()}"]
        )
    return path


def load_register_map(name_or_path: str, base_dir: Path | None = None) -> dict[str, Any]:
    """Read a register map (shipped name or file) into a mapping.

    The lead's loader may read the file itself to keep line numbers; this is the
    plain form for tools and tests.

    Raises
    ------
    ConfigError
        When the file is missing or not a YAML mapping.
    """
    path = register_map_path(name_or_path, base_dir)
    # Read like a project file: size and node caps, messages by line without quoting.
    diag = Diagnostics(default_file=str(path))
    data = load_yaml_file(path, diag)
    if diag.issues:
        raise ConfigError([f"cannot read register map: {i}" for i in diag.issues])
    if not isinstance(data, dict):
        raise ConfigError(
            [f"{path}: expected a mapping with 'objects', found {type(data).__name__}"]
        )
    return data


def register_map_issues(settings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Problems of every register map in resolved ``modbus_drives`` settings.

    Returns ``(key_path, message)`` with paths relative to the device settings
    (``register_map.objects.statusword.address``, ``drives.winch1.register_map...``).
    """
    from runtime.drivers.modbus.drive import ModbusDrives

    return ModbusDrives.check_settings(settings)


def _join(prefix: str, path: str) -> str:
    return f"{prefix}.{path}" if path else prefix
