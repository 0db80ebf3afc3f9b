"""``plc retain show|clear CONFIG``: what the retain file of a project holds, or remove it."""

from __future__ import annotations

import json
from datetime import UTC, datetime

from io_config.builder import retain_file
from io_config.project import Project
from runtime.retain import newest, slot_paths
from tools.commands.console import EXIT_FAIL, EXIT_OK
from tools.run.project_loading import load


def _retained_names(config: str, overrides: list[str]) -> tuple[list[str], Project]:
    project = load(config, overrides)
    settings = project.section("plc").get("retain") or {}
    names = [n for n, v in project.variables.items() if v.retain]
    names += list(settings.get("parameters", []))
    return names, project


def retain_show(config: str, overrides: list[str]) -> int:
    """Print both slots' state and the newest slot's values beside the project's items."""
    names, project = _retained_names(config, overrides)
    file = retain_file(project)
    if not names:
        print(f"{config}: retains nothing (no variable with retain: true, no "
              "plc.retain.parameters)")
        return EXIT_OK
    best, slots = newest(file)
    for slot in slots:
        when = ""
        if slot.path.exists():
            mtime = datetime.fromtimestamp(slot.path.stat().st_mtime, UTC)
            when = f", written {mtime:%Y-%m-%d %H:%M:%S} UTC"
        state = slot.problem or f"valid, sequence {slot.sequence}"
        print(f"{slot.path}: {state}{when}")
    if best is None or best.payload is None:
        print("no valid slot: the next run starts from the initial values")
        return EXIT_OK
    saved = best.payload["items"]
    print(f"newest: {best.path.name} (sequence {best.sequence}, PLC time "
          f"{best.payload.get('saved_time_s')} s, project {best.payload.get('project')!r})")
    width = max(len(n) for n in [*names, *saved])
    for name in names:
        entry = saved.get(name)
        if entry is None:
            print(f"  {name:<{width}}  (not saved yet: initial value)")
            continue
        value = json.dumps(entry.get("value"))
        if len(value) > 60:
            value = value[:57] + "..."
        print(f"  {name:<{width}}  {entry.get('type'):<6} {value}")
    for name in saved:
        if name not in names:
            print(f"  {name:<{width}}  (saved, no longer retained: ignored)")
    return EXIT_OK


def retain_clear(config: str, overrides: list[str]) -> int:
    """Remove both slots: the next run starts from the initial values."""
    _, project = _retained_names(config, overrides)
    file = retain_file(project)
    removed = 0
    for path in slot_paths(file):
        try:
            path.unlink()
        except FileNotFoundError:
            continue
        except OSError as err:
            print(f"plc: cannot remove {path}: {err.strerror}")
            return EXIT_FAIL
        removed += 1
        print(f"removed {path}")
    if not removed:
        print(f"{file}.0/.1: nothing to remove")
    return EXIT_OK
