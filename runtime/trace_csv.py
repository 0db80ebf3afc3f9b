"""The columns of a trace and their CSV text: the layout (widths and kinds), the header
(names, and units as a comment line) and rows, each number written as its column's
kind asks (see :mod:`runtime.trace`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
import numpy.typing as npt


class ColumnKind(Enum):
    """How a column's numbers are written."""

    INTEGER = "integer"  # integers and booleans: "3", "1"
    REAL = "real"  # shortest round-trip text: "0.1", "1e-05", "nan"


@dataclass(frozen=True)
class TraceColumn:
    """One traced variable (scalar or array).

    Attributes
    ----------
    name
        Variable name; array elements become ``name[i]``.
    width
        0 for a scalar, n for an array of n elements.
    kind
        Formatting of the values.
    unit
        Unit text for the units line ("" for none).
    """

    name: str
    width: int
    kind: ColumnKind
    unit: str = ""

    def header_names(self) -> list[str]:
        """CSV header fields of this column."""
        if self.width == 0:
            return [self.name]
        return [f"{self.name}[{i}]" for i in range(self.width)]


def column_layout(names: Sequence[str], values: Sequence[Any] | None,
                  widths: Mapping[str, int], kinds: Mapping[str, ColumnKind],
                  units: Mapping[str, str]) -> list[TraceColumn]:
    """The columns of ``names``: width and kind as given, else from the first row
    ``values`` (a scalar is width 0; bool and integer values are INTEGER, else REAL).

    Raises
    ------
    ValueError
        For a value of more than one dimension.
    """
    layout: list[TraceColumn] = []
    for k, name in enumerate(names):
        v = values[k] if values is not None else None
        if name in widths:
            width = widths[name]
        elif v is None:
            width = 0
        else:
            shape = np.shape(v)
            if len(shape) > 1:
                raise ValueError(f"trace column {name!r}: expected a scalar or a 1-D "
                                 f"array, found shape {shape}")
            width = shape[0] if shape else 0
        kind = kinds.get(name, ColumnKind.REAL if v is None else _infer_kind(v))
        layout.append(TraceColumn(name, width, kind, units.get(name, "")))
    return layout


def _infer_kind(value: object) -> ColumnKind:
    if isinstance(value, (bool, int, np.bool_, np.integer)):
        return ColumnKind.INTEGER
    if isinstance(value, np.ndarray) and value.dtype.kind in "biu":
        return ColumnKind.INTEGER
    return ColumnKind.REAL


class CsvRows:
    """Formats rows of the layout ``columns`` (after the time and cycle columns).

    Parameters
    ----------
    columns
        The traced columns, in order.
    float_format
        Format spec for reals (e.g. ``".6g"``); None writes the shortest exact text.
    """

    def __init__(self, columns: list[TraceColumn], float_format: str | None) -> None:
        self.columns = columns
        real = _real_formatter(float_format)
        self._formats: list[Callable[[float], str]] = [real, _format_integer]
        for col in columns:
            f = _format_integer if col.kind is ColumnKind.INTEGER else real
            self._formats.extend([f] * max(col.width, 1))

    def header(self, time_column: str, cycle_column: str, with_units: bool) -> str:
        """The header line, and the ``# unit,...`` comment line when ``with_units``."""
        fields = [time_column, cycle_column]
        units = ["s", ""]
        for col in self.columns:
            fields.extend(col.header_names())
            units.extend([col.unit] * max(col.width, 1))
        text = ",".join(fields) + "\n"
        return text + ("# " + ",".join(units) + "\n" if with_units else "")

    def lines(self, rows: npt.NDArray[Any]) -> str:
        """CSV lines of ``rows`` (shape ``(n, 2 + value columns)``), each ending in a
        newline."""
        formats = self._formats
        return "".join(",".join([f(x) for f, x in zip(formats, row, strict=True)]) + "\n"
                       for row in rows.tolist())


def _format_integer(x: float) -> str:
    # Stored as float64; an integer column that received a fraction stays readable.
    if x.is_integer():
        return str(int(x))
    return repr(x)


def _real_formatter(spec: str | None) -> Callable[[float], str]:
    if spec is None:
        return float.__repr__

    def fmt(x: float) -> str:
        return format(x, spec) if math.isfinite(x) else repr(x)

    return fmt
