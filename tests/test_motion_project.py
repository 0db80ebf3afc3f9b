"""The ``axes:`` section: its errors (``FILE:LINE:COL``), the PLC it builds, and a run of
a project with an axis on a simulated CANopen drive."""

from __future__ import annotations

import re
import textwrap
import uuid
from pathlib import Path
from typing import Any

import pytest

from function_blocks.motion.axis_block import AxisBlock
from function_blocks.motion.axis_cycle import AxisCycle
from io_config.builder import build_plc
from io_config.project import load_project
from runtime.clock import VirtualClock
from runtime.errors import ConfigError

EDS = Path(__file__).resolve().parents[1] / "io_config" / "eds" / "winch_drive.eds"


def project_text(channel: str = "axes-test") -> str:
    return textwrap.dedent(f"""\
        tasks:
          main: {{interval_ms: 10}}
          slow: {{interval_ms: 100}}
        devices:
          drives:
            driver: canopen
            interface: virtual
            channel: {channel}
            sync_period_ms: 10
            drives:
              winch1: {{node_id: 1, eds: {EDS}}}
              winch2: {{node_id: 2, eds: {EDS}}}
        axes:
          winch1:
            drive: drives.winch1
            counts_per_unit: 1000.0
            unit: mm
            limits: {{velocity: 200.0, acceleration: 2000.0, jerk: 40000.0,
                      position_min: -10.0, position_max: 500.0}}
            following_error_window: 5.0
        variables:
          powered: {{type: BOOL}}
          done: {{type: BOOL}}
          busy: {{type: BOOL}}
          position_mm: {{type: LREAL}}
        blocks:
          power:
            type: MC_Power
            params: {{Axis: winch1}}
            inputs: {{Enable: true}}
            outputs: {{Status: powered}}
          move:
            type: MC_MoveAbsolute
            params: {{Axis: winch1}}
            inputs: {{Execute: powered, Position: 100.0, Velocity: 150.0}}
            outputs: {{Done: done, Busy: busy}}
          where:
            type: MC_ReadActualPosition
            params: {{Axis: winch1}}
            inputs: {{Enable: true}}
            outputs: {{Position: position_mm}}
        """)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "project.yaml"
    path.write_text(text)
    return path


def issues_of(tmp_path: Path, text: str) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_project(write(tmp_path, text))
    return info.value.issues


def one(issues: list[str], key: str, needle: str) -> str:
    pattern = re.compile(rf"^.*project\.yaml:\d+:\d+: {re.escape(key)}: ")
    hits = [i for i in issues if pattern.match(i) and needle in i]
    assert hits, f"no {key!r} issue with {needle!r} in {issues}"
    return hits[0]


def edited(old: str, new: str) -> str:
    text = project_text()
    assert old in text
    return text.replace(old, new)


def test_the_project_loads_and_builds_with_bound_blocks(tmp_path: Path) -> None:
    project = load_project(write(tmp_path, project_text()))
    assert list(project.axes) == ["winch1"]
    axis = project.axes["winch1"]
    assert (axis.device, axis.drive, axis.task) == ("drives", "winch1", "main")
    assert axis.config.deceleration == 2000.0  # defaults to the acceleration
    plc = build_plc(project, VirtualClock())
    calls = plc.tasks[0].calls
    assert isinstance(calls[0].block, AxisCycle) and calls[0].block.name == "axis.winch1"
    bound = [c.block for c in calls if isinstance(c.block, AxisBlock)]
    assert len(bound) == 3 and all(b.axis is not None for b in bound)
    assert len({id(b.axis) for b in bound}) == 1


@pytest.mark.parametrize(("old", "new", "key", "needle"), [
    ("drive: drives.winch1", "drive: bus.winch1", "axes.winch1.drive",
     "of an enabled device (drives)"),
    ("drive: drives.winch1", "drive: drives.winch9", "axes.winch1.drive",
     "no CiA 402 drive 'winch9' (its drives: winch1, winch2)"),
    ("counts_per_unit: 1000.0", "counts_per_unit: 0.0", "axes.winch1.counts_per_unit",
     "other than 0"),
    ("jerk: 40000.0", "jerk: -1.0", "axes.winch1.limits.jerk", "> 0"),
    ("position_max: 500.0", "position_max: -20.0", "axes.winch1.limits.position_max",
     "above position_min"),
    ("unit: mm", "unit: mm\n    mode: pv", "axes.winch1.mode",
     "needs the drive in profile velocity: set devices.drives.drives.winch1.mode: pv"),
    ("unit: mm", "unit: mm\n    mode: pp", "axes.winch1.mode",
     "needs the drive in profile position: set devices.drives.drives.winch1.mode: pp"),
    ("unit: mm", "unit: mm\n    homing: {method: drive, zero_speed: 0.0}",
     "axes.winch1.homing.zero_speed", "expected a finite number > 0"),
    ("unit: mm", "unit: mm\n    spin: 3", "axes.winch1.spin", "unknown key"),
    ("params: {Axis: winch1}\n    inputs: {Execute", "params: {Axis: winch7}\n    inputs: "
     "{Execute", "blocks.move.params.Axis", "expected an axis of the axes: section (winch1)"),
    ("type: MC_Power\n    params: {Axis: winch1}", "type: MC_Power\n    task: slow\n"
     "    params: {Axis: winch1}", "blocks.power.task", "cycled in task 'main'"),
    ("outputs: {Status: powered}", "outputs: {Status: drives.winch1.enable}",
     "blocks.power.outputs.Status", "written by axis 'winch1'"),
    ("type: MC_Power\n    params: {Axis: winch1}", "type: MC_Power",
     "blocks.power.params", "missing required parameter 'Axis'"),
])
def test_axis_errors_name_file_line_and_key(tmp_path: Path, old: str, new: str, key: str,
                                            needle: str) -> None:
    one(issues_of(tmp_path, edited(old, new)), key, needle)


def test_homing_by_the_drive_needs_the_homing_objects_in_its_eds(tmp_path: Path) -> None:
    vendor = EDS.parent / "nm_s200.eds"  # a vendor drive's EDS, without 0x6098
    text = edited("unit: mm", "unit: mm\n    homing: {method: drive}").replace(
        f"winch1: {{node_id: 1, eds: {EDS}}}", f"winch1: {{node_id: 1, eds: {vendor}}}")
    one(issues_of(tmp_path, text), "axes.winch1.homing.method",
        "the drive's EDS lacks what its homing needs: 0x6098sub0")


def test_two_axes_on_one_drive(tmp_path: Path) -> None:
    text = project_text().replace(
        "    following_error_window: 5.0\n",
        "    following_error_window: 5.0\n  twin: {drive: drives.winch1, counts_per_unit: 1.0,"
        "\n         limits: {velocity: 1.0, acceleration: 1.0, jerk: 1.0}}\n")
    one(issues_of(tmp_path, text), "axes.twin.drive", "already belongs to axis 'winch1'")


def test_a_project_moves_its_axis_on_the_simulated_drive(tmp_path: Path,
                                                         plc_run: Any) -> None:
    text = project_text(channel=f"axes-{uuid.uuid4().hex[:10]}") + "device_simulation: {}\n"
    text = text.replace("      winch2: {node_id: 2, eds: " + str(EDS) + "}\n", "")
    result = plc_run(write(tmp_path, text), cycles=150,
                     record=["done", "busy", "position_mm", "drives.winch1.position_actual"])
    result.assert_state("run")
    result.assert_no_faults("error")
    result.assert_value("busy", cycle=10, expected=True)
    result.assert_value("done", cycle=-1, expected=True)
    result.assert_value("drives.winch1.position_actual", cycle=-1, expected=100000)
    assert result.value("position_mm", cycle=-1) == pytest.approx(100.0)


def test_a_project_moves_an_axis_in_profile_position(tmp_path: Path, plc_run: Any) -> None:
    text = project_text(channel=f"axes-{uuid.uuid4().hex[:10]}") + "device_simulation: {}\n"
    text = text.replace("      winch2: {node_id: 2, eds: " + str(EDS) + "}\n", "")
    text = text.replace(f"winch1: {{node_id: 1, eds: {EDS}}}",
                        f"winch1: {{node_id: 1, eds: {EDS}, mode: pp}}")
    text = text.replace("    unit: mm\n", "    unit: mm\n    mode: pp\n")
    result = plc_run(write(tmp_path, text), cycles=150,
                     record=["done", "busy", "drives.winch1.position_actual"])
    result.assert_state("run")
    result.assert_no_faults("error")
    result.assert_value("busy", cycle=10, expected=True)
    result.assert_value("done", cycle=-1, expected=True)
    result.assert_value("drives.winch1.position_actual", cycle=-1, expected=100000)


ST_PROGRAM = """
VAR_GLOBAL
    winch1 : AXIS_REF := (AxisName := 'winch1');
END_VAR

PROGRAM SEQUENCE
VAR_OUTPUT
    done : BOOL;
END_VAR
VAR
    power : MC_Power;
    move : MC_MoveRelative;
END_VAR
power(Axis := winch1, Enable := TRUE);
move(Axis := winch1, Execute := power.Status, Distance := -4.0, Velocity := 50.0,
     Done => done);
END_PROGRAM
"""


def test_an_st_program_moves_the_axis_in_a_project(tmp_path: Path, plc_run: Any) -> None:
    (tmp_path / "sequence.st").write_text(ST_PROGRAM)
    text = project_text(channel=f"axes-{uuid.uuid4().hex[:10]}")
    text = text[:text.index("blocks:")] + textwrap.dedent("""\
        st_sources: [sequence.st]
        blocks:
          sequence:
            type: SEQUENCE
            outputs: {done: done}
        device_simulation: {}
        """)
    result = plc_run(write(tmp_path, text), cycles=80,
                     record=["done", "drives.winch1.position_actual"])
    result.assert_state("run")
    result.assert_value("done", cycle=-1, expected=True)
    result.assert_value("drives.winch1.position_actual", cycle=-1, expected=-4000)
