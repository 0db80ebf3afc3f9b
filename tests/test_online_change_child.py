"""Online change with its ST compiled in a child process: the PLC's process never parses
or compiles ST itself (its parser and compiler entry points fail here), and still
switches to the edited code or reports the edit's compile errors."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from online_change_rig import OnlineRig, drop_rig, make_rig

from io_config.structured_text import source, st_library
from io_config.structured_text.prebuilt import from_wire, to_wire
from tools.run import online_change_service
from tools.run.online_change_service import OnlineChangeService


def _forbidden(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("the PLC's process parsed or compiled ST")


def _change(rig: OnlineRig) -> dict[str, Any]:
    """An online change while the PLC cycles on the virtual clock, for as long as the
    child process takes (its seconds of wall time: the rig's own loop is bounded in
    PLC cycles)."""
    answer: dict[str, Any] = {}
    thread = threading.Thread(target=lambda: answer.update(
        rig.service.change(None, False, "test")), name="online-change-child-test")
    thread.start()
    deadline = time.monotonic() + 300
    while thread.is_alive() and time.monotonic() < deadline:
        rig.plc.run(0.01)
        time.sleep(0.001)  # not a timing: lets the wall clock pass for the child
    thread.join(10.0)
    return answer


@pytest.fixture
def rig(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[OnlineRig]:
    r = make_rig(tmp_path)
    r.service = OnlineChangeService(r.plc, r.service.project, str(r.config),
                                    compile_elsewhere=True)
    r.service.install()
    try:
        r.plc.run(0.5)
        for module, name in ((st_library, "compile_sources"), (st_library, "_read"),
                             (st_library, "LibraryCompiler"), (source, "_parse"),
                             (source, "read_source"), (st_library, "read_source")):
            monkeypatch.setattr(module, name, _forbidden)
        # The generated module's compile() (a global of st_library, shadowing the builtin).
        monkeypatch.setattr(st_library, "compile", _forbidden, raising=False)
        yield r
    finally:
        monkeypatch.undo()
        drop_rig(r)


def test_an_st_edit_compiled_in_the_child_is_applied(rig: OnlineRig) -> None:
    rig.write(step=3)
    answer = _change(rig)
    assert answer["outcome"] == "applied", answer
    assert answer["prepare"]["loaded_in"] == "child process"
    assert "unpickle_failed" not in answer["prepare"]["steps_s"]  # the child's project
    assert answer["change"]["blocks"]["code_changed"] == ["counter"]
    at = answer["switch"]["cycle"]
    rig.plc.run(0.1)
    assert rig.value("count") == at + 3 * (rig.plc.tasks[0].cycles - at)
    assert not rig.plc.active_faults()


def test_the_project_loaded_here_uses_the_childs_st(rig: OnlineRig,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # The child's pickled project refused: this process loads the YAML itself, with the
    # ST libraries the child compiled.
    def refuse(data: bytes, namespaces: dict[str, dict[str, Any]]) -> Any:
        raise ValueError("refused by the test")

    monkeypatch.setattr(online_change_service, "load_project_dump", refuse)
    rig.write(step=4)
    answer = _change(rig)
    assert answer["outcome"] == "applied", answer
    at = answer["switch"]["cycle"]
    rig.plc.run(0.1)
    assert rig.value("count") == at + 4 * (rig.plc.tasks[0].cycles - at)


def test_an_st_syntax_error_found_by_the_child_is_reported(rig: OnlineRig) -> None:
    text = (rig.folder / "counter.st").read_text()
    (rig.folder / "counter.st").write_text(text.replace("count := n;", "count := n +;"))
    answer = _change(rig)
    assert answer["outcome"] == "invalid", answer
    assert answer["prepare"]["loaded_in"] == "child process"
    assert any(e.startswith(f"{rig.folder / 'counter.st'}:8:") for e in answer["errors"]), \
        answer["errors"]
    n = rig.value("count")
    rig.plc.run(0.1)
    assert rig.value("count") == n + 10  # the running program is untouched


def test_wire_format_round_trip_and_garbage() -> None:
    lib = st_library.compile_text("FUNCTION_BLOCK FB_A\nVAR_OUTPUT q : INT; END_VAR\n"
                                  "q := q + 2;\nEND_FUNCTION_BLOCK\n", "<wire>")
    assert lib.built is not None
    key = (("<wire>", 1.0),)
    back = from_wire(to_wire({key: lib.built, (("bad.st", 2.0),): ("bad.st:1:1: x",)}))
    built = back[key]
    assert not isinstance(built, tuple)
    block = st_library.instantiate(built).block("FB_A")("a")
    assert block.call is not None
    assert back[(("bad.st", 2.0),)] == ("bad.st:1:1: x",)
    with pytest.raises(ValueError, match="not a compiled ST library"):
        from_wire(b"garbage")
