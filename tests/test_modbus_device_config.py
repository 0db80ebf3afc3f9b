"""Mistakes in a ``modbus`` device's blocks are FILE:LINE:COL errors of ``plc validate``."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from io_config.project import load_project
from runtime.errors import ConfigError

HEAD = """\
tasks:
  main: {interval_ms: 10}
devices:
  io:
    driver: modbus
    port: 5502
    blocks:
"""


def errors(tmp_path: Path, blocks: str) -> list[str]:
    p = tmp_path / "project.yaml"
    p.write_text(HEAD + textwrap.indent(textwrap.dedent(blocks), " " * 6))
    with pytest.raises(ConfigError) as info:
        load_project(p)
    return [i.split(": ", 1)[1] for i in info.value.issues]


def located(tmp_path: Path, blocks: str) -> list[str]:
    p = tmp_path / "project.yaml"
    p.write_text(HEAD + textwrap.indent(textwrap.dedent(blocks), " " * 6))
    with pytest.raises(ConfigError) as info:
        load_project(p)
    return info.value.issues


def test_a_good_device_declares_typed_addressed_variables(tmp_path: Path) -> None:
    p = tmp_path / "project.yaml"
    p.write_text(HEAD + textwrap.indent(textwrap.dedent("""\
        di: {function: read_discrete_inputs, address: 0, count: 8,
             points: {start: {at: 0, address: "%IX0.0"}, stop: {at: 1, address: "%IX0.1"}}}
        ai: {function: read_input_registers, address: 0, count: 2,
             points: {level: {at: 0, scale: 0.01, address: "%IL8"}}}
        do: {function: write_coils, address: 0, count: 2, points: {motor: {at: 0}}}
        """), " " * 6))
    project = load_project(p)
    v = project.variables
    assert str(v["io.start"].address) == "%IX0.0" and v["io.start"].iec_type.value == "BOOL"
    assert v["io.level"].iec_type.value == "LREAL"
    assert v["io.motor"].area.value == "Q" and "io.ok" in v


def test_overlapping_register_blocks(tmp_path: Path) -> None:
    issues = located(tmp_path, """\
        a: {function: read_holding_registers, address: 10, count: 10, points: {x: {at: 0}}}
        b: {function: read_holding_registers, address: 15, count: 10, points: {y: {at: 0}}}
        c: {function: write_registers, address: 12, count: 2, points: {z: {at: 0}}}
        d: {function: read_input_registers, address: 12, count: 2, points: {w: {at: 0}}}
        """)
    assert len(issues) == 1, issues  # a write over a read (readback), other tables: fine
    assert issues[0].startswith(f"{tmp_path / 'project.yaml'}:9:")
    assert ("devices.io.blocks.b.address: block 'b' reads holding registers 15..24 of unit 1, "
            "overlapping block 'a' (10..19)") in issues[0]


def test_quantity_point_and_bit_mistakes(tmp_path: Path) -> None:
    issues = errors(tmp_path, """\
        big: {function: read_input_registers, address: 0, count: 126, points: {a: {at: 0}}}
        one: {function: write_coil, address: 0, count: 2, points: {b: {at: 0}}}
        out: {function: read_input_registers, address: 0, count: 2,
              points: {c: {at: 1, data_type: float32}}}
        bits: {function: read_coils, address: 0, count: 8, points: {d: {at: 0, bit: 2}}}
        flag: {function: read_holding_registers, address: 100, count: 2,
               points: {e: {at: 0, data_type: bool}, f: {at: 0, bit: 1}, g: {at: 0}}}
        """)
    assert issues == [
        "devices.io.blocks.big.count: read_input_registers carries at most 125, found 126",
        "devices.io.blocks.one.count: write_coil carries at most 1, found 2",
        "devices.io.blocks.out.points.c.at: point needs registers 1..2, the block has 2 (0..1)",
        "devices.io.blocks.bits.points.d.bit: read_coils carries bits: 'bit' is only for "
        "register blocks",
        "devices.io.blocks.flag.points.e.bit: a bool in a register block needs 'bit' (0..15)",
        "devices.io.blocks.flag.points.g.at: registers 0..0 overlap point 'f'",
    ]


def test_address_area_size_and_unknown_function(tmp_path: Path) -> None:
    issues = errors(tmp_path, """\
        a: {function: read_coils, address: 0, count: 1, points: {a: {at: 0, address: "%QX0.0"}}}
        b: {function: read_input_registers, address: 0, count: 2,
            points: {b: {at: 0, data_type: int32, address: "%IW0"}}}
        c: {function: read_everything, address: 0, count: 1, points: {c: {at: 0}}}
        """)
    text = "\n".join(issues)
    assert "devices.io.blocks.a.points.a.address: expected a %I address" in text
    assert "devices.io.blocks.b.points.b.address: expected a 32-bit address for DINT" in text
    assert "devices.io.blocks.c.function: expected one of 'read_coils'" in text
