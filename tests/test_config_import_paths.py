"""Every malformed ``package.module:ClassName`` is a FILE:LINE:COL config error."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from io_config.project import load_project
from runtime.errors import ConfigError
from runtime.import_path import import_attribute, split_import_path

ROOT = Path(__file__).resolve().parents[1]
HEAD = "tasks:\n  main: {interval_ms: 10}\n"

MALFORMED = [".foo:X", "..foo:X", ":X", ":", "foo:", "a..b:X", "x.:Y", " os : system ",
             "a\\0b:X", "os:system:x", "1os:X", "os:1X", "os/path:X", "foo.:"]


def _issues(tmp_path: Path, text: str) -> list[str]:
    p = tmp_path / "project.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_project(p)
    return info.value.issues


@pytest.mark.parametrize("name", MALFORMED)
def test_malformed_block_type(tmp_path: Path, name: str) -> None:
    issues = _issues(tmp_path, HEAD + f'blocks:\n  b:\n    type: "{name}"\n')
    assert len(issues) == 1
    assert issues[0].startswith(f"{tmp_path / 'project.yaml'}:5:5: blocks.b.type: expected "
                                "'package.module:ClassName'"), issues


@pytest.mark.parametrize("name", MALFORMED)
def test_malformed_driver(tmp_path: Path, name: str) -> None:
    issues = _issues(tmp_path, HEAD + f'devices:\n  d:\n    driver: "{name}"\n')
    assert len(issues) == 1
    assert issues[0].startswith(f"{tmp_path / 'project.yaml'}:5:5: devices.d.driver: cannot "
                                "import driver"), issues
    assert "expected 'package.module:ClassName'" in issues[0]


def test_module_that_fails_while_importing(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "broken_plugin.py").write_text("raise RuntimeError('plugin cannot start')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match="module 'broken_plugin' failed while importing: "
                                         "RuntimeError: plugin cannot start"):
        import_attribute("broken_plugin:Block")
    issues = _issues(tmp_path, HEAD + "blocks:\n  b:\n    type: broken_plugin:Block\n"
                                      "devices:\n  d:\n    driver: broken_plugin:Driver\n")
    assert [i.split(": ", 2)[1] for i in issues] == ["blocks.b.type", "devices.d.driver"]


def test_well_formed_paths_still_resolve() -> None:
    assert split_import_path("function_blocks.filters.lowpass:LowPass") == (
        "function_blocks.filters.lowpass", "LowPass")
    from function_blocks.filters.lowpass import LowPass

    assert import_attribute("function_blocks.filters.lowpass:LowPass") is LowPass
    with pytest.raises(ValueError, match="has no class 'Nope'"):
        import_attribute("function_blocks.filters.lowpass:Nope")
    with pytest.raises(ValueError, match="cannot import module 'no_such_module_here'"):
        import_attribute("no_such_module_here:X")


@pytest.mark.parametrize("line", ['type: ".foo:X"', 'driver: ".x:Y"', 'driver: ":Y"'])
def test_validate_exits_2_not_internal_error(tmp_path: Path, line: str) -> None:
    section = "blocks" if line.startswith("type") else "devices"
    p = tmp_path / "bad.yaml"
    p.write_text(HEAD + f"{section}:\n  b:\n    {line}\n")
    out = subprocess.run([sys.executable, "-m", "tools.cli", "validate", str(p)], cwd=ROOT,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith(f"{p}:5:5: {section}.b.")
    assert "internal error" not in out.stderr
