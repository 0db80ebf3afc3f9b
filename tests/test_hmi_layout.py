"""HMI layout: parsing, defaults, and errors that name the key."""

from __future__ import annotations

from typing import Any

import pytest

from hmi.web.layout import HMI_LAYOUT_SCHEMA, HmiLayout, LayoutError, trend_base_name
from tools.hmi_demo.demo_plc import DEMO_LAYOUT, DemoPlc

FULL: dict[str, Any] = {
    "tracking": {
        "anchors_mm": [[-400, -400], [400, -400], [400, 400], [-400, 400]],
        "ee_size_mm": 37,
        "ee_x": "axis.ee_x_mm",
        "ee_y": "axis.ee_y_mm",
        "magnet_x": "tracking.magnet_x_mm",
        "magnet_y": "tracking.magnet_y_mm",
        "true_x": "sim.true_x_mm",
        "true_y": "sim.true_y_mm",
    },
    "sensors": {
        "field": "sensors.bz_filt_mT",
        "fitted": "lm.fitted_mT",
        "rows": 5,
        "cols": 5,
        "pitch_mm": 8,
    },
    "trends": ["lm.x_mm", "lm.y_mm", "lm.z_mm", "sensors.bz_filt_mT[12]"],
    "parameters": ["tracking.deadband_mm", "lowpass.cutoff_hz"],
}


def issues_of(data: Any) -> dict[str, str]:
    with pytest.raises(LayoutError) as info:
        HmiLayout.from_dict(data)
    assert isinstance(info.value, ValueError)
    return dict(info.value.issues)


def test_full_layout_parses_with_values_and_defaults() -> None:
    layout = HmiLayout.from_dict(FULL)
    assert layout.tracking is not None and layout.sensors is not None
    assert layout.tracking.anchors_mm[1] == (400.0, -400.0)
    assert layout.tracking.ee_size_mm == 37.0
    assert layout.tracking.trail_points == 600
    assert layout.sensors.rows == 5 and layout.sensors.pitch_mm == 8.0
    assert layout.trends[-1] == "sensors.bz_filt_mT[12]"
    assert layout.trend_window_s == 60.0
    assert layout.title == "Soft PLC"


def test_names_are_unique_and_strip_element_index() -> None:
    names = HmiLayout.from_dict(FULL).names()
    assert len(names) == len(set(names))
    assert "sensors.bz_filt_mT" in names
    assert "sensors.bz_filt_mT[12]" not in names
    assert trend_base_name("a.b[3]") == "a.b" and trend_base_name("a.b") == "a.b"


def test_empty_or_missing_views_degrade_to_no_view() -> None:
    empty: list[dict[str, Any] | None] = [None, {}]
    for data in empty:
        layout = HmiLayout.from_dict(data)
        assert layout.tracking is None and layout.sensors is None
        assert layout.names() == []
    only_trends = HmiLayout.from_dict({"trends": ["x"]})
    assert only_trends.to_dict()["tracking"] is None
    assert only_trends.names() == ["x"]


def test_missing_names_against_variable_info() -> None:
    layout = HmiLayout.from_dict({**FULL, "trends": ["lm.x_mm", "nowhere.var"]})
    missing = layout.missing_names(DemoPlc().variable_info())
    assert missing == ["nowhere.var"]


def test_unknown_key_is_named() -> None:
    issues = issues_of({"trend": ["x"]})
    assert "hmi.trend" in issues
    assert "unknown key" in issues["hmi.trend"]


def test_every_problem_is_reported_with_its_key_path() -> None:
    bad = {
        "tracking": {
            "anchors_mm": [[0, 0], [1, "a"]],
            "ee_x": "axis.x",
            "magnet_x": "m.x",
            "ee_size_mm": -3,
        },
        "sensors": {"rows": 0, "field": 5},
        "trends": "lm.x_mm",
        "parameters": ["ok", "has space"],
        "trend_window_s": 0,
    }
    issues = issues_of(bad)
    assert "found 2 items" in issues["hmi.tracking.anchors_mm"]
    assert "required" in issues["hmi.tracking.ee_y"]
    assert "magnet_x and magnet_y" in issues["hmi.tracking"]
    assert "positive" in issues["hmi.tracking.ee_size_mm"]
    assert ">= 1" in issues["hmi.sensors.rows"]
    assert "variable name" in issues["hmi.sensors.field"]
    assert "list of variable names" in issues["hmi.trends"]
    assert "has space" in issues["hmi.parameters[1]"]
    assert "hmi.trend_window_s" in issues


def test_anchor_item_errors_say_what_arrived() -> None:
    data = {"tracking": {**FULL["tracking"], "anchors_mm": [[0, 0], [1, 2], [3, "x"]]}}
    issues = issues_of(data)
    assert (
        "str" in issues["hmi.tracking.anchors_mm[2]"]
        or "list" in issues["hmi.tracking.anchors_mm[2]"]
    )


def test_not_a_mapping_and_custom_path() -> None:
    with pytest.raises(LayoutError) as info:
        HmiLayout.from_dict([1, 2], path="project.hmi")  # type: ignore[arg-type]
    assert info.value.issues[0][0] == "project.hmi"
    assert "mapping" in str(info.value)


def test_to_dict_round_trips() -> None:
    layout = HmiLayout.from_dict(FULL)
    assert HmiLayout.from_dict(layout.to_dict()) == layout
    assert HmiLayout.from_dict(DEMO_LAYOUT).to_dict()["sensors"]["cols"] == 5


def test_schema_lists_the_same_keys() -> None:
    assert set(HMI_LAYOUT_SCHEMA.fields) == set(HmiLayout.from_dict(FULL).to_dict())
