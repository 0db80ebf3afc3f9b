"""Every kind of configuration error names the file, the line and the key path."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from io_config.project import Project, load_project
from runtime.errors import ConfigError

GOOD = """\
tasks:
  main:
    interval_ms: 10
variables:
  a: {type: BOOL}
  q: {type: BOOL, area: output}
  t: {type: TIME, initial: 0.5}
blocks:
  delay:
    type: TON
    inputs: {IN: a, PT: t}
    outputs: {Q: q}
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "project.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def errors(tmp_path: Path, text: str, overrides: list[str] | None = None) -> list[str]:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_project(path, overrides)
    return info.value.issues


def one(issues: list[str], needle: str) -> str:
    hits = [i for i in issues if needle in i]
    assert hits, f"no issue with {needle!r} in {issues}"
    return hits[0]


def test_good_project_loads(tmp_path: Path) -> None:
    project = load_project(write(tmp_path, GOOD))
    assert isinstance(project, Project)
    assert project.tasks["main"].blocks == ["delay"]


def test_syntax_error_has_line_and_column(tmp_path: Path) -> None:
    issues = errors(tmp_path, "tasks:\n  main: {interval_ms: 10\nvariables: {}\n")
    assert len(issues) == 1
    assert issues[0].startswith(f"{tmp_path / 'project.yaml'}:")
    assert "<syntax>" in issues[0]


def test_unknown_key_names_line_and_path(tmp_path: Path) -> None:
    text = GOOD.replace("    interval_ms: 10\n", "    interval_ms: 10\n    intervall: 5\n")
    issue = one(errors(tmp_path, text), "tasks.main.intervall")
    assert ":4:5: tasks.main.intervall: unknown key" in issue


def test_wrong_type_says_expected_and_found(tmp_path: Path) -> None:
    issue = one(errors(tmp_path, GOOD.replace("interval_ms: 10", "interval_ms: fast")),
                "interval_ms")
    assert ":3:5: tasks.main.interval_ms: expected a number, found 'fast' (a string)" in issue


def test_out_of_range(tmp_path: Path) -> None:
    issue = one(errors(tmp_path, GOOD.replace("interval_ms: 10", "interval_ms: -1")),
                "interval_ms")
    assert "expected a value >= 0.001, found -1" in issue


def test_unknown_variable_in_wiring(tmp_path: Path) -> None:
    issue = one(errors(tmp_path, GOOD.replace("{IN: a, PT: t}", "{IN: b, PT: t}")),
                "blocks.delay.inputs.IN")
    assert ":11:" in issue and "unknown variable 'b'" in issue


def test_type_mismatch(tmp_path: Path) -> None:
    text = GOOD.replace("a: {type: BOOL}", "a: {type: LREAL}")
    issue = one(errors(tmp_path, text), "blocks.delay.inputs.IN")
    assert "expected a BOOL variable, found 'a' of type LREAL" in issue


def test_two_writers_to_one_output(tmp_path: Path) -> None:
    text = GOOD + textwrap.indent(
        "delay2:\n  type: TON\n  inputs: {IN: a, PT: t}\n  outputs: {Q: q}\n", "  ")
    issue = one(errors(tmp_path, text), "blocks.delay2.outputs.Q")
    assert ":16:" in issue and "already has a writer" in issue and ":12" in issue


def test_block_writing_an_input_variable(tmp_path: Path) -> None:
    text = GOOD.replace("q: {type: BOOL, area: output}", "q: {type: BOOL, area: input}")
    assert "inputs are written by devices" in one(errors(tmp_path, text), "outputs.Q")


def test_duplicate_names_and_keys(tmp_path: Path) -> None:
    text = GOOD.replace("  t: {type: TIME, initial: 0.5}\n",
                        "  t: {type: TIME, initial: 0.5}\n  t: {type: TIME}\n")
    issue = one(errors(tmp_path, text), "duplicate key")
    assert ":8:3: variables.t: duplicate key 't'" in issue


def test_duplicate_and_overlapping_addresses(tmp_path: Path) -> None:
    text = GOOD.replace("a: {type: BOOL}", "a: {type: BOOL, area: input, address: '%IX1.0'}")
    text = text.replace("t: {type: TIME, initial: 0.5}",
                        "t: {type: TIME, initial: 0.5}\n  w: {type: INT, area: input, "
                        "address: '%IW0'}\n  w2: {type: INT, area: input, address: '%IW0'}")
    issues = errors(tmp_path, text)
    assert "overlaps %IX1.0 of a" in one(issues, "variables.w.address")
    assert "overlaps %IW0 of w" in one(issues, "variables.w2.address")


def test_bad_address_and_area_mismatch(tmp_path: Path) -> None:
    text = GOOD.replace("a: {type: BOOL}", "a: {type: BOOL, address: '%QX0.0'}")
    assert "memory area" in one(errors(tmp_path, text), "variables.a.address")


def test_interval_not_multiple_of_base_tick(tmp_path: Path) -> None:
    text = "plc: {base_tick_ms: 4}\n" + GOOD
    issue = one(errors(tmp_path, text), "tasks.main.interval_ms")
    assert ":4:5:" in issue and "multiple of the base tick 4 ms, found 10 ms" in issue


def test_unknown_block_type_and_param(tmp_path: Path) -> None:
    text = GOOD.replace("type: TON", "type: TONN")
    assert "standard block" in one(errors(tmp_path, text), "blocks.delay.type")
    text = GOOD.replace("    outputs: {Q: q}\n", "    outputs: {Q: q}\n    params: {PX: 1}\n")
    assert "unknown parameter" in one(errors(tmp_path, text), "blocks.delay.params.PX")


def test_unknown_port(tmp_path: Path) -> None:
    text = GOOD.replace("outputs: {Q: q}", "outputs: {QQ: q}")
    assert "unknown output of TON" in one(errors(tmp_path, text), "blocks.delay.outputs.QQ")


def test_unknown_driver(tmp_path: Path) -> None:
    text = GOOD + "devices:\n  bus: {driver: profibus}\n"
    assert "unknown driver 'profibus'" in one(errors(tmp_path, text), "devices.bus.driver")


def test_all_errors_reported_at_once(tmp_path: Path) -> None:
    text = GOOD.replace("interval_ms: 10", "interval_ms: x").replace("{IN: a,", "{IN: zz,")
    text = text.replace("a: {type: BOOL}", "a: {type: BOOLEAN}")
    issues = errors(tmp_path, text)
    assert len(issues) >= 3


def test_set_override_is_checked_like_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD)
    project = load_project(path, ["tasks.main.interval_ms=20"])
    assert project.tasks["main"].settings["interval_ms"] == 20.0
    issues = errors(tmp_path, GOOD, ["tasks.main.interval_ms=-3"])
    assert issues == ["--set:1:1: tasks.main.interval_ms: expected a value >= 0.001, found -3"]
    issues = errors(tmp_path, GOOD, ["tasks.main.intervall=3", "noequals"])
    assert "--set:1:1: tasks.main.intervall: unknown key" in issues[0]
    assert issues[1].startswith("--set:2:1:")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_project(tmp_path / "nope.yaml")
    assert "cannot read" in info.value.issues[0]


def test_not_utf8(tmp_path: Path) -> None:
    p = tmp_path / "bin.yaml"
    p.write_bytes(b"tasks: \xff\xfe\n")
    with pytest.raises(ConfigError) as info:
        load_project(p)
    assert "expected UTF-8" in info.value.issues[0]
