"""Project variants (extends, !replace, null), parameter files and wiring forms."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
import yaml

from io_config.project import load_project
from io_config.section_settings import RetainSettings
from runtime.errors import ConfigError
from tools.run.project_loading import load

BASE = """\
tasks:
  main: {interval_ms: 10}
variables:
  a: {type: BOOL}
  q: {type: BOOL, area: output}
  n: {type: INT}
  t: {type: TIME, initial: 0.5}
blocks:
  delay:
    type: TON
    inputs: {IN: NOT a, PT: t}
    outputs: {Q: q}
  count:
    type: CTU
    inputs: {CU: q, R: false, PV: 3}
    outputs: {CV: n}
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_extends_merges_replaces_and_removes(tmp_path: Path) -> None:
    write(tmp_path, "base.yaml", BASE)
    variant = write(tmp_path, "variant.yaml", """\
        extends: base.yaml
        tasks:
          main: {interval_ms: 20}
        blocks:
          count: null
          delay: !replace
            type: TOF
            inputs: {IN: a, PT: 1.0}
            outputs: {Q: q}
        """)
    project = load_project(variant)
    assert project.tasks["main"].settings["interval_ms"] == 20.0
    assert sorted(project.blocks) == ["delay"]
    delay = project.blocks["delay"]
    assert delay.cls.__name__ == "TOF"
    assert delay.inputs["IN"].negate is False  # replaced whole, not merged


def test_errors_point_at_the_file_that_holds_the_value(tmp_path: Path) -> None:
    write(tmp_path, "base.yaml", BASE.replace("PV: 3", "PV: many"))
    variant = write(tmp_path, "variant.yaml", "extends: base.yaml\ntasks:\n  main: {prio: 1}\n")
    with pytest.raises(ConfigError) as info:
        load_project(variant)
    issues = info.value.issues
    assert any(i.startswith(f"{tmp_path / 'base.yaml'}:") and "blocks.count.inputs.PV" in i
               for i in issues), issues
    assert any(i.startswith(f"{variant}:3:") and "tasks.main.prio: unknown key" in i
               for i in issues), issues


def test_extends_cycle_is_an_error(tmp_path: Path) -> None:
    write(tmp_path, "a.yaml", "extends: b.yaml\ntasks: {main: {}}\n")
    b = write(tmp_path, "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ConfigError) as info:
        load_project(b)
    assert any("extends" in i and "cycles" in i for i in info.value.issues)


def test_params_file_reads_a_hall_baseline(tmp_path: Path) -> None:
    baseline = {"kind": "hall_baseline", "version": 1, "channels": 3,
                "baseline_mT": [0.1, -0.2, 0.3], "samples": 10}
    (tmp_path / "baseline.yaml").write_text(yaml.safe_dump(baseline))
    project_text = """\
        tasks: {main: {}}
        variables:
          counts: {type: "DINT[3]"}
          field: {type: "LREAL[3]"}
        blocks:
          adc:
            type: function_blocks.acquisition.adc:AdcToField
            params_file: baseline.yaml
            inputs: {counts: counts}
            outputs: {field_mT: field}
        """
    project = load_project(write(tmp_path, "p.yaml", project_text))
    assert project.blocks["adc"].params["baseline_mT"] == pytest.approx([0.1, -0.2, 0.3])
    baseline["baseline_mT"] = [0.1, "x", 0.3]
    (tmp_path / "baseline.yaml").write_text(yaml.safe_dump(baseline))
    with pytest.raises(ConfigError) as info:
        load_project(tmp_path / "p.yaml")
    assert any(i.startswith(f"{tmp_path / 'baseline.yaml'}:") for i in info.value.issues)


def test_not_needs_a_bool_input_and_gather_needs_the_right_count(tmp_path: Path) -> None:
    text = BASE.replace("outputs: {CV: n}", "outputs: {CV: NOT n}")
    with pytest.raises(ConfigError) as info:
        load_project(write(tmp_path, "p.yaml", text))
    assert any("blocks.count.outputs.CV" in i for i in info.value.issues)
    text = """\
        tasks: {main: {}}
        variables:
          p1: {type: DINT}
          p2: {type: DINT}
          ok: {type: "BOOL[4]"}
        blocks:
          axis:
            type: function_blocks.cdpr.motion_axis:CdprMotionAxis
            inputs: {position_actual: [p1, p2]}
        """
    with pytest.raises(ConfigError) as info:
        load_project(write(tmp_path, "g.yaml", text))
    assert any("expected 4 variables, found 2" in i for i in info.value.issues)


CONFIG_DIR = Path(__file__).resolve().parents[1] / "io_config"


def test_relative_paths_are_relative_to_the_file_they_are_written_in(tmp_path: Path) -> None:
    # A site overlay kept elsewhere (/etc/... on a machine) extends the shipped project:
    # the base's eds: and st_sources stay the base's, the overlay's own are its own.
    site = tmp_path / "site"
    (site / "eds_local").mkdir(parents=True)
    eds = (CONFIG_DIR / "eds" / "io_module_401.eds").read_text()
    (site / "eds_local" / "panel.eds").write_text(eds)
    overlay = write(site, "cell.yaml", f"""\
        extends: {CONFIG_DIR / "conveyor_demo.yaml"}
        plc:
          retain: {{file: state/retain}}
        """)
    project = load(str(overlay))
    assert project.devices["panel"].settings["nodes"]["panel"]["eds"] == str(
        CONFIG_DIR / "eds" / "io_module_401.eds")
    assert RetainSettings.from_project(project).file == site / "state" / "retain"
    own = write(site, "own.yaml", f"""\
        extends: {CONFIG_DIR / "conveyor_demo.yaml"}
        devices:
          panel:
            nodes:
              panel: {{eds: eds_local/panel.eds}}
        """)
    assert load(str(own)).devices["panel"].settings["nodes"]["panel"]["eds"] == str(
        site / "eds_local" / "panel.eds")
    # A --set value is relative to the file given on the command line.
    assert load(str(overlay), ["devices.panel.nodes.panel.eds=eds_local/panel.eds"]
                        ).devices["panel"].settings["nodes"]["panel"]["eds"] == str(
        site / "eds_local" / "panel.eds")
    st = write(site, "st.yaml", f"extends: {CONFIG_DIR / 'capsule_tracking_st.yaml'}\n")
    assert "tracker" in load(str(st)).blocks  # compiled from the base's st_sources
