"""Online change on the virtual clock: the change set, the state carried over, the
refusals that leave the PLC untouched, forces kept, and no leak over many changes.

The PLC cycles on the virtual clock while the change is prepared on another thread
(as the HMI's request thread does), and switches at a cycle boundary."""

from __future__ import annotations

import os
import random
import resource
from collections.abc import Iterator
from pathlib import Path

import pytest
from online_change_rig import OnlineRig, drop_rig, make_rig

from io_config.change_set import diff_projects
from runtime.iec_types import IecType
from runtime.state_transfer import StepKind, plan_transfer, widens
from tools.run.project_loading import load

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def rig(tmp_path: Path) -> Iterator[OnlineRig]:
    r = make_rig(tmp_path)
    try:
        r.plc.run(0.5)
        yield r
    finally:
        drop_rig(r)


def test_an_st_counter_edited_keeps_counting(rig: OnlineRig) -> None:
    before = rig.value("count")
    assert before == 50
    rig.write(step=3)
    answer = rig.change()
    assert answer["outcome"] == "applied", answer
    assert answer["change"]["blocks"]["code_changed"] == ["counter"]
    assert "_v_N" in answer["state"]["counter"]["copied"]
    at = answer["switch"]["cycle"]
    # The counter went on from its value: +1 per cycle up to the switch, +3 after.
    rig.plc.run(0.1)
    cycles_after = rig.plc.tasks[0].cycles - at
    assert rig.value("count") == at + 3 * cycles_after
    assert not rig.plc.active_faults()
    assert rig.plc.status()["online_change"]["count"] == 1


def test_dry_run_shows_the_change_and_changes_nothing(rig: OnlineRig) -> None:
    rig.write(step=5)
    block = next(iter(rig.plc.blocks()))
    answer = rig.change(dry_run=True)
    assert answer["outcome"] == "dry_run"
    assert answer["change"]["blocks"]["code_changed"] == ["counter"]
    assert next(iter(rig.plc.blocks())) is block
    n = rig.value("count")
    rig.plc.run(0.1)
    assert rig.value("count") == n + 10  # still +1 per cycle


def test_a_parameter_change_keeps_the_instance_and_its_state(rig: OnlineRig) -> None:
    gain = next(b for b in rig.plc.blocks() if b.name == "gain")
    rig.write(k=2.0)
    answer = rig.change()
    assert answer["outcome"] == "applied", answer
    assert answer["change"]["blocks"]["params_changed"] == {
        "gain": {"K": {"from": 1.0, "to": 2.0}}}
    assert "gain" in answer["kept_instances"]
    assert next(b for b in rig.plc.blocks() if b.name == "gain") is gain
    calls = gain.__dict__["calls"]
    rig.plc.run(0.01)
    assert rig.value("gain_out") == 2.0 * (calls + 1)


def test_python_block_code_reloaded_and_its_state_carried(rig: OnlineRig) -> None:
    old = next(b for b in rig.plc.blocks() if b.name == "gain")
    rig.write(factor=10.0)
    answer = rig.change()
    assert answer["outcome"] == "applied", answer
    assert answer["change"]["blocks"]["code_changed"] == ["gain"]
    new = next(b for b in rig.plc.blocks() if b.name == "gain")
    assert new is not old and new.__dict__["calls"] >= old.__dict__["calls"]
    calls = new.__dict__["calls"]
    rig.plc.run(0.01)
    assert rig.value("gain_out") == 10.0 * (calls + 1)
    assert any(f.endswith(f"{rig.module}.py") for f in answer["files"])


EXTRA = """\
  extra:
    type: FB_Extra
    outputs: {ticks: ticks}
"""


def test_a_block_added_starts_fresh_and_removed_gets_fb_exit(rig: OnlineRig) -> None:
    rig.write(variables="  ticks: {type: DINT}", blocks=EXTRA)
    answer = rig.change()
    assert answer["outcome"] == "applied", answer
    assert answer["change"]["blocks"]["added"] == ["extra"]
    assert answer["change"]["variables"]["added"] == ["ticks"]
    assert answer["change"]["tasks"]["main"]["after"] == ["counter", "gain", "extra"]
    rig.plc.run(0.1)
    # New: from its initial value at the switch's cycle on.
    assert rig.value("ticks") == rig.plc.tasks[0].cycles - answer["switch"]["cycle"]
    count = rig.value("count")
    rig.write()
    answer = rig.change()
    assert answer["outcome"] == "applied", answer
    assert answer["change"]["blocks"]["removed"] == ["extra"]
    assert "ticks" not in rig.plc.image
    rig.plc.run(0.02)
    # FB_exit of the removed instance counted in the library's VAR_GLOBAL, which the
    # recompiled library took over; the counter went on.
    assert rig.value("exits") == 1
    assert rig.value("count") > count


@pytest.mark.parametrize("edit, reason", [
    ({"interval_ms": 20}, "tasks.main.interval_ms: changed from 10 to 20"),
    ({"variables": "  sensor_2: {type: LREAL, area: input}"}, "variables.sensor_2: added: "
                                                               "an I/O variable"),
])
def test_refused_changes_leave_the_plc_untouched(rig: OnlineRig, edit: dict[str, object],
                                                 reason: str) -> None:
    rig.write(step=7, **edit)  # type: ignore[arg-type]
    blocks = list(rig.plc.blocks())
    answer = rig.change()
    assert answer["outcome"] == "refused"
    assert any(e.startswith(reason) and e.endswith("needs a restart")
               for e in answer["errors"]), answer["errors"]
    assert list(rig.plc.blocks()) == blocks
    n = rig.value("count")
    rig.plc.run(0.1)
    assert rig.value("count") == n + 10
    assert rig.plc.status()["online_change"]["count"] == 0


def test_retype_of_an_io_variable_is_refused(rig: OnlineRig) -> None:
    text = rig.config.read_text().replace("sensor: {type: LREAL, area: input}",
                                          "sensor: {type: DINT, area: input}")
    rig.config.write_text(text)
    answer = rig.change()
    assert answer["outcome"] == "refused"
    assert answer["errors"][0].startswith("variables.sensor: retyped from I LREAL to I DINT")


def test_an_invalid_project_is_answered_with_its_errors(rig: OnlineRig) -> None:
    (rig.folder / "counter.st").write_text("FUNCTION_BLOCK FB_Counter\nx := ;\n")
    answer = rig.change()
    assert answer["outcome"] == "invalid"
    assert any("counter.st:" in e for e in answer["errors"])
    assert rig.plc.status()["online_change"]["last"]["outcome"] == "invalid"


def test_only_yaml_files_of_the_project_folder(rig: OnlineRig, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="in its folder"):
        rig.change(config="/etc/passwd")
    with pytest.raises(ValueError, match="in its folder"):
        rig.change(config=str(rig.folder / "counter.st"))


def test_forces_survive_a_change(rig: OnlineRig) -> None:
    rig.plc.force("run", False, "test")
    rig.plc.run(0.02)
    n = rig.value("count")
    rig.write(step=2)
    assert rig.change()["outcome"] == "applied"
    rig.plc.run(0.1)
    assert rig.value("count") == n  # still forced off
    assert [f["name"] for f in rig.plc.force_list()] == ["run"]
    rig.plc.release_force("run", "test")
    rig.plc.run(0.01)
    assert rig.value("count") == n + 2


def test_device_changes_are_refused() -> None:
    project = ROOT / "io_config" / "capsule_tracking.yaml"
    old = load(str(project))
    new = load(str(project), ["devices.adc.timeout_ms=9", "tasks.capsule.priority=3"])
    reasons = diff_projects(old, new).restart_reasons
    assert any(r.startswith("devices.adc: its settings or mapping changed") for r in reasons)
    assert any(r.startswith("tasks.capsule.priority") for r in reasons)
    assert diff_projects(old, load(str(project))).empty


def test_widening_rules() -> None:
    assert widens(IecType.INT, IecType.DINT) and widens(IecType.REAL, IecType.LREAL)
    assert widens(IecType.DINT, IecType.LREAL) and widens(IecType.USINT, IecType.INT)
    assert not widens(IecType.DINT, IecType.INT) and not widens(IecType.LREAL, IecType.DINT)
    assert not widens(IecType.UDINT, IecType.DINT)


def test_internal_values_carried_by_kind() -> None:
    class Old:
        def __init__(self) -> None:
            self.a, self.b, self.c, self.d = 3, 1.5, [1, 2], "x"

    class New:
        def __init__(self) -> None:
            self.a, self.b, self.c, self.d, self.e = 0.0, 0, [0, 0, 0], "", 7

    plan = plan_transfer(Old(), New())
    assert [(s.name, s.kind) for s in plan.steps] == [("a", StepKind.TO_FLOAT),
                                                      ("d", StepKind.MOVE)]
    assert set(plan.initialised) == {"b", "c", "e"}
    new = New()
    plan.apply(Old(), new)
    assert (new.a, new.b, new.d) == (3.0, 0, "x")


def _rss_mb() -> float:
    """This process's resident set now (MB), from /proc (Linux)."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * resource.getpagesize() / 1e6


LOOPS = int(os.environ.get("PLC_ONLINE_CHANGE_LOOPS", "50"))
"""Changes in a row (CI: 50; by hand: PLC_ONLINE_CHANGE_LOOPS=1000)."""


def test_many_changes_in_a_row_keep_state_and_memory(rig: OnlineRig) -> None:
    rnd = random.Random(25)
    rss = []
    step = 1
    for i in range(LOOPS):
        new_step, k = rnd.randint(1, 4), float(rnd.randint(1, 5))
        rig.write(step=new_step, k=k)
        old = next(b for b in rig.plc.blocks() if b.name == "counter")
        answer = rig.change()
        assert answer["outcome"] in ("applied", "unchanged"), (i, answer)
        new = next(b for b in rig.plc.blocks() if b.name == "counter")
        if new_step != step:
            assert new is not old and "_v_N" in answer["state"]["counter"]["copied"]
        step = new_step
        count = rig.value("count")
        # The counter went on from its value, by the new step from the next cycle on.
        assert new.__dict__["_v_N"] == count >= old.__dict__["_v_N"]
        rig.plc.run(0.01)
        assert rig.value("count") == count + step, i
        assert rig.value("gain_out") == k * next(
            b for b in rig.plc.blocks() if b.name == "gain").__dict__["calls"]
        rss.append(_rss_mb())
    assert not rig.plc.active_faults()
    assert max(rss[9:]) - rss[9] < 10.0, (rss[9], max(rss[9:]), rss[-1])
