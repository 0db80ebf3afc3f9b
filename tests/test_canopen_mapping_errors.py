"""Every mistake in a node's PDO mapping is a FILE:LINE:COL error of ``plc validate``."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from io_config.project import load_project
from runtime.errors import ConfigError

EDS_DIR = Path(__file__).resolve().parents[1] / "io_config" / "eds"

HEAD = f"""\
tasks:
  main: {{interval_ms: 10}}
devices:
  bus:
    driver: canopen
    channel: t
    heartbeat_consumer_ms: 0
    drives:
      d1:
        node_id: 1
        eds: {EDS_DIR / "nm_s200.eds"}
"""


def errors(tmp_path: Path, node_tail: str) -> list[str]:
    p = tmp_path / "project.yaml"
    p.write_text(HEAD + textwrap.indent(textwrap.dedent(node_tail), " " * 8))
    with pytest.raises(ConfigError) as info:
        load_project(p)
    return info.value.issues


def one(tmp_path: Path, node_tail: str) -> str:
    issues = errors(tmp_path, node_tail)
    assert len(issues) == 1, issues
    return issues[0]


def test_good_mapping_validates(tmp_path: Path) -> None:
    p = tmp_path / "project.yaml"
    p.write_text(HEAD + textwrap.indent(textwrap.dedent("""\
        tpdos:
          - objects: [0x6041, 0x6064]
          - objects: [{object: 0x606C, type: LINT, address: "%IL0"}, 0x6077]
            transmission_type: 1
          - objects: ["Drive Temperatures.Motor Temperature"]
            transmission_type: 255
            inhibit_time_ms: 5
            event_timer_ms: 100
        rpdos:
          - objects: [Control Word, Target Position]
          - objects: [{object: Target Torque, variable: torque_limit}]
        """), " " * 8))
    project = load_project(p)
    v = project.variables
    assert v["bus.d1.velocity_actual_value"].iec_type.value == "LINT"
    assert str(v["bus.d1.velocity_actual_value"].address) == "%IL0"
    assert v["bus.d1.torque_actual_value"].iec_type.value == "INT"
    assert v["bus.d1.drive_temperatures_2"].iec_type.value == "INT"
    assert v["bus.d1.torque_limit"].area.value == "Q"


def test_unknown_eds_name(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        tpdos:
          - objects: [0x6041, Actual Positon]
        """)
    assert msg.startswith(f"{tmp_path / 'project.yaml'}:13:31: devices.bus.drives.d1.tpdos[0]"
                          ".objects[1]: node 1: object 'Actual Positon' is not in the EDS"), msg


def test_unmappable_object(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        tpdos:
          - objects: [0x6041, 0x6064, 0x6065]
        """)
    assert ":13:" in msg and "tpdos[0].objects[2]" in msg
    assert "0x6065sub0 (Following Error Window) is not PDO-mappable" in msg


def test_access_of_rpdo_object(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        rpdos:
          - objects: [0x6040, 0x607A, Status Word]
        """)
    assert "rpdos[0].objects[2]" in msg and "an RPDO needs a writable object" in msg


def test_pdo_over_64_bits(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        tpdos:
          - objects: [0x6041, 0x6064]
          - objects: [0x606C, 0x60F4, 0x6077]
        """)
    assert ":14:" in msg and "tpdos[1].objects" in msg and "80 bits, more than 64" in msg


def test_type_that_does_not_fit(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        tpdos:
          - objects: [0x6041, 0x6064]
          - objects: [{object: 0x606C, type: INT}]
        """)
    assert ":14:" in msg and "tpdos[1].objects[0].type" in msg
    assert "INT does not fit 0x606Csub0 (Velocity Actual Value" in msg
    assert "cannot hold -2147483648..2147483647" in msg


def test_address_of_the_wrong_area_and_role_objects(tmp_path: Path) -> None:
    issues = errors(tmp_path, """\
        tpdos:
          - objects: [{object: 0x6041, variable: sw}, 0x6064]
          - objects: [{object: 0x606C, address: "%QD0"}, {object: 0x6077, address: "%ID8"}]
        """)
    text = "\n".join(issues)
    assert "tpdos[0].objects[0].variable" in text and "CiA 402 role variables" in text
    assert "tpdos[1].objects[0].address" in text and "expected a %I address" in text
    assert "tpdos[1].objects[1].address" in text and "expected a 16-bit address for INT" in text


def test_drive_without_the_role_objects_and_missing_pdo(tmp_path: Path) -> None:
    issues = errors(tmp_path, """\
        tpdos:
          - objects: [0x6041, 0x606C]
        """)
    assert any("TPDOs must map 0x6064sub0" in i for i in issues), issues
    p = tmp_path / "nodes.yaml"
    p.write_text(HEAD.replace("    drives:\n      d1:", "    nodes:\n      d1:")
                 .replace("nm_s200.eds", "winch_drive.eds") + textwrap.indent(textwrap.dedent("""\
        tpdos:
          - objects: [0x6041]
          - objects: [0x6064]
          - objects: [0x606C]
        """), " " * 8))
    with pytest.raises(ConfigError) as info:
        load_project(p)
    assert [i.split(": ", 1)[1] for i in info.value.issues] == [
        "devices.bus.nodes.d1.tpdos[2]: node 1: TPDO3 needs 0x1802sub1, which the EDS "
        "does not have"]


def test_profile_that_does_not_match_the_eds_and_bad_eds(tmp_path: Path) -> None:
    msg = one(tmp_path, """\
        profile: cia401
        """)
    assert "profile" in msg and "is not a CiA 401 device" in msg
    bad = tmp_path / "bad.eds"
    bad.write_text("[FileInfo]\nnot an eds\n")
    p = tmp_path / "bad.yaml"
    p.write_text(HEAD.replace(str(EDS_DIR / "nm_s200.eds"), str(bad)))
    with pytest.raises(ConfigError) as info:
        load_project(p)
    assert len(info.value.issues) == 1
    assert "devices.bus.drives.d1.eds: node 1: EDS" in info.value.issues[0]
    assert "not a valid EDS" in info.value.issues[0]


def test_two_nodes_on_one_node_id(tmp_path: Path) -> None:
    p = tmp_path / "clash.yaml"
    p.write_text(HEAD + f"""\
    nodes:
      io:
        node_id: 1
        eds: {EDS_DIR / "io_module_401.eds"}
        profile: cia401
""")
    with pytest.raises(ConfigError) as info:
        load_project(p)
    assert [i.split(": ", 1)[1] for i in info.value.issues] == [
        "devices.bus.nodes.io.node_id: nodes 'd1' and 'io' share node id 1"]
