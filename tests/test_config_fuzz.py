"""No malformed YAML gives a traceback or a hang: only ConfigError or a valid project."""

from __future__ import annotations

from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from io_config.project import load_project
from runtime.errors import ConfigError

DEMO = Path(__file__).resolve().parents[1] / "io_config" / "demo_standard_blocks.yaml"
DEMO_TEXT = DEMO.read_text()

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
trees = st.recursive(scalars, lambda children: st.one_of(
    st.lists(children, max_size=4),
    st.dictionaries(st.text(min_size=1, max_size=10), children, max_size=4)), max_leaves=25)


def _load(tmp: Path, text: str) -> None:
    p = tmp / "fuzz.yaml"
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_project(p)
    except ConfigError as err:
        assert err.issues, "a ConfigError must carry at least one issue"
        for issue in err.issues:
            assert issue.count(":") >= 3, issue


FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@FUZZ
@given(st.text(max_size=300))
def test_random_text(tmp_path: Path, text: str) -> None:
    _load(tmp_path, text)


@FUZZ
@given(trees)
def test_random_documents(tmp_path: Path, tree: object) -> None:
    _load(tmp_path, yaml.safe_dump(tree))


@FUZZ
@given(st.integers(0, len(DEMO_TEXT) - 1), st.integers(1, 20), st.text(max_size=8))
def test_mutated_demo(tmp_path: Path, pos: int, cut: int, insert: str) -> None:
    _load(tmp_path, DEMO_TEXT[:pos] + insert + DEMO_TEXT[pos + cut:])


@FUZZ
@given(st.sampled_from(["tasks", "variables", "blocks", "plc", "trace", "devices"]), trees)
def test_replaced_sections(tmp_path: Path, section: str, tree: object) -> None:
    data = yaml.safe_load(DEMO_TEXT)
    data[section] = tree
    _load(tmp_path, yaml.safe_dump(data))


def test_alias_bomb_is_refused(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]")
    p = tmp_path / "bomb.yaml"
    p.write_text("\n".join(lines) + "\n")
    try:
        load_project(p)
    except ConfigError as err:
        assert any("nodes" in i for i in err.issues)
    else:
        raise AssertionError("the alias bomb was accepted")


HOSTILE = [float("nan"), float("inf"), -float("inf"), 10**30, -(10**30), 2**63, "",
           "ARRAY[0..1000000000000] OF LREAL", "ARRAY[0..100000000] OF LREAL",
           "LREAL[99999999999]", "ARRAY[-5..-9] OF BOOL", ".foo:X", ":X", "os:", "os:system",
           "a..b:C", "/dev/zero", "/etc/passwd", "/proc/self/maps", "%IX99999999999.0",
           "x" * 5000, "NOT NOT NOT a", [float("nan")] * 3, {"<<": 1}]


def _leaf_paths(node: object, path: tuple[object, ...] = ()) -> list[tuple[object, ...]]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaf_paths(v, (*path, k))] or [path]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _leaf_paths(v, (*path, i))] or [path]
    return [path]


DEMO_LEAVES = _leaf_paths(yaml.safe_load(DEMO_TEXT))


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(DEMO_LEAVES) - 1), st.sampled_from(HOSTILE)),
                min_size=1, max_size=3))
def test_hostile_values_in_the_demo(tmp_path: Path, edits: list[tuple[int, object]]) -> None:
    """Huge sizes, non-finite numbers, bad import paths and foreign files anywhere in a
    valid project: a config error (never quoting /etc/passwd) or a valid project."""
    data = yaml.safe_load(DEMO_TEXT)
    for index, value in edits:
        *parents, last = DEMO_LEAVES[index]
        node = data
        for part in parents:
            node = node[part]
        node[last] = value
    p = tmp_path / "fuzz.yaml"
    p.write_text(yaml.safe_dump(data))
    try:
        load_project(p)
    except ConfigError as err:
        first_passwd_line = Path("/etc/passwd").read_text().splitlines()[0] \
            if Path("/etc/passwd").is_file() else "\0"
        for issue in err.issues:
            assert issue.count(":") >= 3, issue
            assert first_passwd_line not in issue, issue
