"""The README's ST example compiles, loads from a project and behaves as described."""

from __future__ import annotations

import re
from pathlib import Path

from io_config.project import load_project
from runtime.function_block import CycleContext

README = Path(__file__).resolve().parents[1] / "README.md"


def _example() -> tuple[str, str]:
    text = README.read_text()
    section = text[text.index("## Writing blocks in Structured Text"):]
    st = re.search(r"```st\n(.*?)```", section, re.S)
    yaml = re.search(r"```yaml\n(.*?)```", section, re.S)
    assert st and yaml
    return st.group(1), yaml.group(1)


def test_readme_fill_valve_example(tmp_path: Path) -> None:
    st, blocks = _example()
    (tmp_path / "logic").mkdir()
    (tmp_path / "logic" / "fill_valve.st").write_text(st)
    project = tmp_path / "p.yaml"
    project.write_text(
        "tasks:\n  main: {interval_ms: 100}\nvariables:\n"
        "  tank.level_mm: {type: LREAL}\n  cmd.fill: {type: BOOL}\n"
        "  valve.open: {type: BOOL}\n" + blocks)
    spec = load_project(project).blocks["valve"]
    assert spec.params == {"high_mm": 850.0}
    block = spec.cls("valve", spec.params)
    opened_at = None
    for k in range(40):
        block.__dict__.update(level_mm=500.0 if k < 30 else 860.0, enable=True)
        block.call(CycleContext(now_s=k * 0.1, dt_s=0.1, cycle=k))
        if block.__dict__["open"] and opened_at is None:
            opened_at = k
    assert opened_at == 20          # low level for T#2s, then the valve opens
    assert block.__dict__["open"] is False and block.__dict__["fills"] == 1
