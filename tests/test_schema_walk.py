"""The one walk of settings against a schema: the loader's and the drivers' rules."""

from __future__ import annotations

from pathlib import Path

import pytest

from io_config.diagnostics import Diagnostics
from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import ConfigError
from runtime.schema import Record, Scalar
from runtime.schema_walk import walk

VIEW = Record({"x": Scalar("str"), "size": Scalar("float", default=3.0)}, required=("x",))
OPTIONS = Record({"rate": Scalar("float", default=2.0)})
SCHEMA = Record({"view": VIEW, "options": OPTIONS, "gain": Scalar("float", default=1.0),
                 "file": Scalar("path")})


def test_a_record_not_given_takes_its_defaults_unless_it_has_required_keys() -> None:
    diag = Diagnostics()
    out = walk(SCHEMA, {}, (), diag)
    assert diag.issues == []
    # No default can make a view (its "x" is required): it stays absent, as not given.
    assert out == {"options": {"rate": 2.0}, "gain": 1.0}


def test_loader_and_driver_report_the_same_problems(tmp_path: Path) -> None:
    data = {"gain": float("inf"), "view": {"size": "big"}, "file": "missing.txt",
            "colour": 1}
    diag = Diagnostics(default_file="p.yaml")
    walk(SCHEMA, data, ("dev",), diag, tmp_path)
    with pytest.raises(ConfigError) as err:
        resolve_settings(SCHEMA, data, "dev")
    loader = sorted(issue.split(": ", 1)[1] for issue in diag.issues)  # no FILE:LINE:COL
    driver = sorted(err.value.issues)
    assert [i.split(" (looked at")[0] for i in loader] == [
        i.split(" (looked at")[0] for i in driver]
    assert any("gain: expected a finite number, found inf" in i for i in driver)
    assert any("dev.file: expected an existing file, found 'missing.txt'" in i
               for i in driver)
    assert any("dev.view: missing required key 'x'" in i for i in driver)
    assert any("dev.colour: unknown key" in i for i in driver)
