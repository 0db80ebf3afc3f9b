"""A block's ``params_file:``: parameters read from another YAML file.

The file is a plain mapping of parameters, or a Hall calibration or baseline
document (``kind: hall_calibration | hall_baseline``, as ``plc baseline`` writes it).
It is not a project file: a wrong path may name any file on the machine
(``/etc/passwd``), so messages about it give the position in that file and what was
expected, never the text found there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from io_config.diagnostics import Diagnostics, Location
from io_config.yaml_source import load_yaml_file
from runtime.function_block import Port
from runtime.schema_walk import KeyPath, format_path, kind_of


@dataclass
class ParamsFile:
    """Parameters read from a file, and where each top-level key is in it."""

    values: dict[str, Any] = field(default_factory=dict)
    marks: dict[str, Location] = field(default_factory=dict)


def read_params_file(file: str, path: KeyPath, diag: Diagnostics) -> ParamsFile:
    """Read ``file`` (the checked ``params_file`` of the block at ``path[:-1]``).

    Problems go to ``diag``: syntax errors at their position in the file, anything
    else at ``path`` (the ``params_file`` key of the project).
    """
    sub = Diagnostics(default_file=file)
    data = load_yaml_file(Path(file), sub)
    diag.issues.extend(sub.issues)
    if data is None:
        return ParamsFile()
    if not isinstance(data, dict):
        diag.add(path, f"expected a mapping of parameters in {file}, found {kind_of(data)}")
        return ParamsFile()
    marks = {str(k[0]): loc for k, loc in sub.marks.items() if len(k) == 1}
    return ParamsFile(_params_document(data, file, diag), marks)


def _params_document(data: dict[str, Any], file: str, diag: Diagnostics) -> dict[str, Any]:
    from function_blocks.acquisition.calibration import (
        BASELINE_KIND,
        CALIBRATION_KIND,
        CalibrationFileError,
        parse_baseline,
        parse_calibration,
    )
    from io_config.overrides import parse_key_path

    kind = data.get("kind")
    if kind not in (BASELINE_KIND, CALIBRATION_KIND):
        return data
    sub = Diagnostics(default_file=file)
    load_yaml_file(Path(file), sub)  # positions of the document's keys
    try:
        if kind == BASELINE_KIND:
            return {"baseline_mT": parse_baseline(data).baseline_mT.tolist()}
        cal = parse_calibration(data)
        return {"gain": cal.gain.tolist(), "offset_mT": cal.offset_mT.tolist(),
                "calibration_source": Path(file).name,
                "calibration_created_utc": cal.created_utc}
    except CalibrationFileError as err:
        for key, message in err.problems:
            try:
                sub_path: KeyPath = parse_key_path(key) if key else ()
            except ValueError:
                sub_path = (key,)
            sub.add(sub_path, message)
        diag.issues.extend(sub.issues)
        return {}


def file_issue(loaded: ParamsFile, key: str, path: KeyPath, message: str,
               diag: Diagnostics) -> None:
    """Report a problem of the file's parameter ``key`` at its position in the file.

    ``path`` is the ``params_file`` key path of the project; the key itself is not
    named (it is text of the file), its line and column are.
    """
    loc = loaded.marks.get(key)
    if loc is None:
        diag.add(path, message)
        return
    diag.issues.append(f"{loc.file}:{loc.line}:{loc.column}: {format_path(path)}: {message}")


def expectation(port: Port[Any], value: Any) -> str:
    """``expected type LREAL (25,) >= 0, found a list of 24 items``: what a parameter
    needs and what kind of value was found, without quoting the value."""
    shape = f" {port.shape}" if port.shape else ""
    bounds = "".join(f" {op} {b:g}" for op, b in ((">=", port.minimum), ("<=", port.maximum))
                     if b is not None)
    found = kind_of(value)
    if isinstance(value, list):
        found = f"a list of {len(value)} items"
    elif isinstance(value, np.ndarray):
        found = f"an array of shape {value.shape}"
    return f"expected type {port.iec_type.value}{shape}{bounds}, found {found}"
