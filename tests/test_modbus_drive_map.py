"""Drive register maps: the shipped map, validation messages, loading by name."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from io_config.named_files import resolve_named_files
from io_config.register_map_files import (
    load_register_map,
    register_map_issues,
    shipped_map_names,
)
from runtime.drivers.modbus.drive import ModbusDrives
from runtime.drivers.modbus.drive_register_map import (
    DriveObject,
    DriveRegisterMap,
    validate_register_map,
)
from runtime.errors import ConfigError


@pytest.fixture
def generic() -> dict:
    return load_register_map("generic_cia402")


def test_shipped_map_is_valid_and_grouped(generic: dict) -> None:
    assert "generic_cia402" in shipped_map_names()
    assert validate_register_map(generic) == []
    m = DriveRegisterMap(generic)
    # One write (controlword + target) and one read (everything latched) per cycle.
    assert [(g.address, g.count) for g in m.write_groups] == [(0, 3)]
    assert [(g.address, g.count) for g in m.read_groups] == [(10, 5)]
    assert m.slots[DriveObject.TARGET_POSITION].registers == 2


def test_missing_mandatory_objects_named(generic: dict) -> None:
    del generic["objects"]["statusword"]
    del generic["objects"]["target_position"]
    issues = validate_register_map(generic)
    assert (
        "objects.statusword",
        "mandatory CiA 402 object 0x6041 (statusword) is missing",
    ) in issues
    assert any(p == "objects.target_position" and "0x607A" in m for p, m in issues)


def test_overlap_unknown_type_and_unknown_object(generic: dict) -> None:
    bad = copy.deepcopy(generic)
    bad["objects"]["position_actual"]["address"] = 11  # 11..12 overlaps display at 11
    bad["objects"]["error_code"]["data_type"] = "int8"
    bad["objects"]["target_position"]["data_type"] = "float32"
    bad["objects"]["velocity"] = {"address": 40, "data_type": "int32"}
    bad["colour"] = "red"
    issues = dict(validate_register_map(bad))
    assert (
        "overlap modes_of_operation_display (11..11)" in issues["objects.position_actual.address"]
    )
    assert "found 'int8'" in issues["objects.error_code.data_type"]
    assert "found float32" in issues["objects.target_position.data_type"]
    assert "unknown CiA 402 object" in issues["objects.velocity"]
    assert "unknown key" in issues["colour"]


def test_overlap_across_non_adjacent_objects() -> None:
    objects = {
        "controlword": {"address": 0, "data_type": "uint16"},
        "modes_of_operation": {"address": 1, "data_type": "int16"},
        "target_position": {"address": 2, "data_type": "int32"},
        "statusword": {"address": 3, "data_type": "uint16"},
        "position_actual": {"address": 20, "data_type": "int32"},
    }
    issues = validate_register_map({"objects": objects})
    assert issues == [
        (
            "objects.statusword.address",
            "registers 3..3 of statusword overlap target_position (2..3)",
        )
    ]


def test_bad_address_and_shape() -> None:
    assert validate_register_map([1, 2]) == [
        ("", "expected a mapping with 'objects', found [1, 2]")
    ]
    issues = dict(
        validate_register_map(
            {"objects": {"controlword": {"address": 70000, "data_type": "uint16"}}}
        )
    )
    assert issues["objects.controlword.address"] == "expected 0..65535, found 70000"


def test_resolve_and_issues_for_the_loader(generic: dict) -> None:
    settings = {
        "register_map": "generic_cia402",
        "drives": {"w1": {"register_map": "generic_cia402"}},
    }
    # The driver names the settings that hold files; the loader reads them in.
    resolved = resolve_named_files(settings, ModbusDrives.named_files, lambda _: Path("."))
    assert resolved["register_map"] == generic
    assert resolved["drives"]["w1"]["register_map"] == generic
    assert register_map_issues(resolved) == []
    resolved["drives"]["w1"]["register_map"]["objects"]["statusword"]["address"] = 0
    issues = register_map_issues(resolved)
    assert issues and issues[0][0] == "drives.w1.register_map.objects.statusword.address"
    with pytest.raises(ConfigError, match="not found; shipped maps"):
        load_register_map("no_such_map")
