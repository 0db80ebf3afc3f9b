"""Hostile sizes are refused before memory is spent, each as a FILE:LINE:COL error.

File size before reading, node count while composing, array elements and the total
process image before a variable is created (``plc.limits``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from io_config import yaml_source
from io_config.diagnostics import Diagnostics
from io_config.limits import DEFAULT_MAX_ARRAY_ELEMENTS, ImageBudget
from io_config.project import load_project
from io_config.register_map_files import load_register_map
from io_config.yaml_source import MAX_FILE_BYTES, MAX_NODES, load_yaml_file, load_yaml_text
from runtime.bounded_read import FileRefused, read_bounded
from runtime.errors import ConfigError
from runtime.iec_types import IecType

ROOT = Path(__file__).resolve().parents[1]
HEAD = "tasks:\n  main: {interval_ms: 10}\n"


def write(tmp_path: Path, text: str, name: str = "project.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def issues_of(path: Path, overrides: list[str] | None = None) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_project(path, overrides)
    return info.value.issues


def only(issues: list[str], needle: str) -> str:
    hits = [i for i in issues if needle in i]
    assert len(hits) == 1, f"expected one issue with {needle!r} in {issues}"
    return hits[0]


# -- file size -----------------------------------------------------------------------

def test_file_over_the_cap_is_refused_unread(tmp_path: Path) -> None:
    p = tmp_path / "huge.yaml"
    with p.open("w") as f:
        f.write(HEAD + "variables:\n  v: {type: LREAL, initial: [")
        f.truncate(MAX_FILE_BYTES + 10)  # a sparse file: its size says it all
    issue = only(issues_of(p), "<file>")
    assert issue.startswith(f"{p}:1:1: <file>: expected a YAML file of at most 1.0 MiB")


def test_file_at_the_cap_is_read(tmp_path: Path) -> None:
    text = HEAD + "# " + "x" * (MAX_FILE_BYTES - len(HEAD) - 3) + "\n"
    p = write(tmp_path, text)
    assert p.stat().st_size == MAX_FILE_BYTES
    assert load_project(p).tasks["main"]


@pytest.mark.parametrize("target", ["/dev/zero", "folder", "fifo"])
def test_special_files_are_refused_without_blocking(tmp_path: Path, target: str) -> None:
    if target == "folder":
        path = tmp_path / "folder.yaml"
        path.mkdir()
    elif target == "fifo":
        path = tmp_path / "pipe.yaml"
        os.mkfifo(path)  # opening it for reading would wait for a writer
    else:
        path = Path(target)
    diag = Diagnostics()
    assert load_yaml_file(path, diag) is None
    assert len(diag.issues) == 1 and "expected a YAML file, found the" in diag.issues[0]


def test_read_bounded_stops_at_the_cap_when_the_size_lies(tmp_path: Path) -> None:
    # /proc files report size 0; the read itself must stop after the cap.
    with pytest.raises(FileRefused, match="larger"):
        read_bounded("/proc/self/maps", 16)
    p = tmp_path / "ok.bin"
    p.write_bytes(b"12345678")
    assert read_bounded(p, 8) == b"12345678"


def test_params_file_on_dev_zero_is_refused(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + textwrap.dedent("""\
        variables:
          a: {type: BOOL}
          q: {type: BOOL}
        blocks:
          t:
            type: TON
            params_file: /dev/zero
            inputs: {IN: a}
            outputs: {Q: q}
        """))
    issue = only(issues_of(p), "/dev/zero")
    assert issue.startswith("/dev/zero:1:1: <file>: expected a YAML file, found the device")


def test_register_map_over_the_cap_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "map.yaml"
    with p.open("w") as f:
        f.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(ConfigError) as info:
        load_register_map(str(p))
    assert "cannot read register map" in info.value.issues[0]
    assert "at most 1.0 MiB" in info.value.issues[0]


# -- node count while composing ------------------------------------------------------

def test_node_cap_stops_composing_early(monkeypatch: pytest.MonkeyPatch) -> None:
    """The composer gives up at the cap, it does not compose the rest of the file."""
    counted: list[int] = []
    original = yaml_source._CountingComposer.compose_node

    def spy(self: yaml_source._CountingComposer, parent: object, index: int) -> object:
        counted.append(self.composed)
        return original(self, parent, index)  # type: ignore[arg-type]

    monkeypatch.setattr(yaml_source._CountingComposer, "compose_node", spy)
    monkeypatch.setattr(yaml_source, "MAX_NODES", 1000)
    n = 3000
    text = HEAD + "variables:\n  v: {type: LREAL, initial: [" + ",".join(["0"] * n) + "]}\n"
    diag = Diagnostics()
    assert load_yaml_text(text, "big.yaml", diag) is None
    assert diag.issues == ["big.yaml:1:1: <root>: expected a document of at most "
                           "1000 nodes (aliases expand)"]
    assert max(counted) == 1000  # stopped at the cap, not after 3x the cap


def test_document_under_the_node_cap_loads() -> None:
    n = MAX_NODES // 2
    text = HEAD + "variables:\n  v: {type: LREAL, initial: [" + ",".join(["0"] * n) + "]}\n"
    data = load_yaml_text(text, "ok.yaml", Diagnostics())
    assert len(data["variables"]["v"]["initial"]) == n


def test_syntax_error_does_not_quote_the_line(tmp_path: Path) -> None:
    p = write(tmp_path, "tasks:\n  main: {interval_ms: 10\nsecret: hunter2\n")
    issue = only(issues_of(p), "<syntax>")
    assert "hunter2" not in issue
    assert issue.startswith(f"{p}:3:")


# -- array and image sizes -----------------------------------------------------------

@pytest.mark.parametrize(("declared", "count"), [
    ("ARRAY[0..100000000] OF LREAL", 100_000_001),
    ("ARRAY[0..1000000000000000000] OF LREAL", 10**18 + 1),
    ("ARRAY[-1000000000000000000..1000000000000000000] OF BOOL", 2 * 10**18 + 1),
    ("LREAL[1000000000000]", 10**12),
])
def test_huge_array_is_a_config_error(tmp_path: Path, declared: str, count: int) -> None:
    p = write(tmp_path, HEAD + f"variables:\n  big: {{type: '{declared}', initial: 1}}\n")
    issue = only(issues_of(p), "variables.big")
    assert issue == (f"{p}:4:9: variables.big.type: expected an array of at most "
                     f"{DEFAULT_MAX_ARRAY_ELEMENTS} elements (plc.limits.max_array_elements), "
                     f"found {count}")


def test_array_cap_is_configurable(tmp_path: Path) -> None:
    text = HEAD + "variables:\n  a: {type: 'ARRAY[0..99999] OF LREAL'}\n"
    p = write(tmp_path, text)
    assert "max_array_elements" in only(issues_of(p), "variables.a.type")
    raised = write(tmp_path, text + "plc:\n  limits: {max_array_elements: 100000}\n", "raised.yaml")
    assert load_project(raised).variables["a"].shape == (100_000,)
    # ... also from the command line
    assert load_project(p, ["plc.limits.max_array_elements=100000"]).variables["a"].shape


def test_limits_have_hard_bounds(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + "plc:\n  limits: {max_array_elements: 1000000000000000000}\n")
    issue = only(issues_of(p), "plc.limits.max_array_elements")
    assert "expected a value <= 10000000" in issue


def test_total_image_size_is_capped(tmp_path: Path) -> None:
    # 600 arrays of 4096 LREAL = 600 x 32 KiB = 18.75 MiB > 16 MiB default cap
    lines = [f"  a{i}: {{type: 'LREAL[4096]'}}" for i in range(600)]
    p = write(tmp_path, HEAD + "variables:\n" + "\n".join(lines) + "\n")
    issues = issues_of(p)
    assert issues, "the image cap was not applied"
    first = issues[0]
    assert "(plc.limits.max_image_bytes)" in first
    # the first variable past 16 MiB: 512 x 32 KiB fit exactly
    assert first.startswith(f"{p}:{4 + 512}:10: variables.a512.type: expected the process "
                            "image to stay within 16777216 bytes")
    assert len(issues) == 600 - 512
    assert load_project(p, ["plc.limits.max_image_bytes=33554432"]).variables["a599"]


def test_device_variables_count_in_the_image(tmp_path: Path) -> None:
    eds = ROOT / "io_config" / "eds" / "winch_drive.eds"
    p = write(tmp_path, HEAD + textwrap.dedent(f"""\
        plc:
          limits: {{max_image_bytes: 1024}}
        variables:
          pad: {{type: 'LREAL[127]'}}
        devices:
          can0:
            driver: canopen
            drives:
              w1: {{node_id: 1, eds: {eds}}}
        """))
    issues = issues_of(p)
    assert any("devices.can0: can0.w1." in i and "max_image_bytes" in i for i in issues), issues


def test_budget_never_multiplies_into_memory() -> None:
    budget = ImageBudget(max_array_elements=10, max_image_bytes=1024)
    assert budget.take(IecType.LREAL, (10**30,)) is not None
    assert budget.used_bytes == 0
    assert budget.take(IecType.LREAL, (10,)) is None
    assert budget.used_bytes == 80


# -- end to end ----------------------------------------------------------------------

def test_validate_refuses_a_big_file_and_a_big_array_quickly(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("w") as f:
        f.write(HEAD)
        f.truncate(59_000_000)  # the 59 MB file of the issue, sparse
    arr = write(tmp_path, HEAD + "variables:\n  big: {type: 'ARRAY[0..100000000] OF LREAL'}\n",
                "arr.yaml")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for path, needle in ((big, "<file>: expected a YAML file of at most"),
                         (arr, "variables.big.type: expected an array of at most")):
        out = subprocess.run([sys.executable, "-m", "tools.cli", "validate", str(path)],
                             cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, out.stderr
        assert needle in out.stderr
        assert "internal error" not in out.stderr


def test_undecodable_command_line_value_is_not_an_internal_error() -> None:
    diag = Diagnostics()
    assert load_yaml_text("name: a\udcffb\n", "--set", diag) is None
    assert diag.issues == ["--set:1:1: <syntax>: expected Unicode text, found an unpaired "
                           "surrogate (undecodable bytes)"]
