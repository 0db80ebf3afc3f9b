"""The process image: named, typed variables in input, output and memory areas.

Inputs are latched by the drivers once at task start and outputs are published once
at task end, so function blocks see one consistent snapshot per cycle. Arrays are
numpy-backed and written in place (one ``copyto``), so 25 sensor values move as one
copy and never reallocate on the cycle.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np

from runtime.address import Address, Area
from runtime.errors import BindingError, OutOfRangeError
from runtime.iec_types import IecType
from runtime.value_check import finite_problem, range_problem


class Quality(IntEnum):
    """Quality of a value, ordered so that ``max`` gives the worst one."""

    GOOD = 0
    STALE = 1
    BAD = 2


Value = bool | int | float | str | np.ndarray


@dataclass
class Variable:
    """One process-image variable.

    Attributes
    ----------
    name
        Dotted name, e.g. ``sensors.bz_mT``.
    area
        Input, output or memory.
    iec_type
        Element type.
    shape
        ``()`` for a scalar, ``(n,)`` for an array of n elements.
    value
        Python scalar, or a numpy array of ``shape`` and ``iec_type.dtype`` that is
        written in place and never replaced.
    quality
        Quality of the value; set by the driver that latched it, or by the block that
        wrote it.
    timestamp_s
        Clock time (s) at which the value was latched or written.
    address
        Optional IEC direct address.
    unit
        Optional unit text shown by the HMI and traces (e.g. ``"mT"``).
    minimum, maximum
        Optional limits enforced on external writes (HMI, ``--set``).
    writable
        Whether the HMI may write it.
    description
        One line for the HMI and traces.
    initial
        Value at start and after a cold reset (defaults to zero / FALSE).
    safe_value
        Value an output takes in STOP and ERROR (defaults to ``initial``).
    retain
        Survives a stop, a kill and a power cut (see :mod:`runtime.retain`).
    drive_command
        Commands a CiA 402 drive (its controlword or target): set by the drive's
        declaration; forcing it needs ``force_allowed``.
    force_allowed
        The project declares ``force: allowed`` on it (see :mod:`runtime.forcing`).
    """

    name: str
    area: Area
    iec_type: IecType
    shape: tuple[int, ...] = ()
    value: Any = None
    quality: Quality = Quality.GOOD
    timestamp_s: float = 0.0
    address: Address | None = None
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    writable: bool = False
    description: str = ""
    initial: Any = None
    safe_value: Any = None
    retain: bool = False
    drive_command: bool = False
    force_allowed: bool = False

    def __post_init__(self) -> None:
        if self.shape:
            arr = np.zeros(self.shape, dtype=self.iec_type.dtype)
            if self.value is not None:
                arr[...] = self.value
            self.value = arr
        elif self.value is None:
            zero: Any = (False if self.iec_type is IecType.BOOL
                         else "" if self.iec_type is IecType.STRING else 0)
            self.value = self.iec_type.coerce(zero)
        else:
            self.value = self.iec_type.coerce(self.value)
        self.initial = self.value.copy() if isinstance(self.value, np.ndarray) else self.value

    @property
    def finite(self) -> bool:
        """True for a REAL/LREAL with a ``min`` or ``max``: NaN and infinities refused."""
        return self.iec_type.is_real and (self.minimum is not None or self.maximum is not None)

    @property
    def is_array(self) -> bool:
        """True for array variables."""
        return bool(self.shape)

    def set(self, value: Any, quality: Quality = Quality.GOOD, timestamp_s: float = 0.0) -> None:
        """Write a value in place (arrays are copied element-wise, never replaced)."""
        if self.shape:
            np.copyto(self.value, value, casting="unsafe")
        else:
            self.value = value
        self.quality = quality
        self.timestamp_s = timestamp_s

    def checked_value(self, value: Any) -> Value:
        """Convert an external value (HMI, command line) and check type and limits.

        Raises
        ------
        ValueError
            Naming what was expected and what was found.
        """
        if self.shape:
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError, OverflowError):
                raise ValueError(f"expected an array of {self.shape} numbers, found "
                                 f"{_short(value)}") from None
            if arr.shape != self.shape:
                raise ValueError(f"expected an array of shape {self.shape}, found {arr.shape}")
            as_bool = self.iec_type is IecType.BOOL  # 1.0 and 0.0 of the float array
            values = [self.iec_type.coerce(int(v) if as_bool and v.is_integer() else v)
                      for v in arr.tolist()]
            out = np.asarray(values, dtype=self.iec_type.dtype)
            self._check_limits(out)
            return out
        v = self.iec_type.coerce(value)
        if isinstance(v, str):
            return v
        self._check_limits(v)
        return v

    def _check_limits(self, value: Any) -> None:
        problem = (finite_problem(value, self.iec_type)
                   or range_problem(value, self.minimum, self.maximum))
        if problem is not None:
            raise OutOfRangeError(problem)

    def reset(self) -> None:
        """Restore the initial value (used at cold start)."""
        self.set(self.initial, Quality.GOOD, 0.0)

    def snapshot_value(self) -> Any:
        """A copy safe to hand to another thread (lists for arrays)."""
        if self.shape:
            return self.value.tolist()
        return self.value


def _short(value: Any) -> str:
    """``repr`` cut to 60 characters, for messages about what arrived."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


@dataclass
class ProcessImage:
    """All variables of a project, by name."""

    variables: dict[str, Variable] = field(default_factory=dict)

    def add(self, var: Variable) -> Variable:
        """Add a variable; raises ``BindingError`` on a duplicate name."""
        if var.name in self.variables:
            raise BindingError(f"duplicate variable {var.name!r}")
        self.variables[var.name] = var
        return var

    def __getitem__(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise BindingError(f"unknown variable {name!r}") from None

    def __contains__(self, name: object) -> bool:
        return name in self.variables

    def __iter__(self) -> Iterator[Variable]:
        return iter(self.variables.values())

    def __len__(self) -> int:
        return len(self.variables)

    def in_area(self, area: Area) -> list[Variable]:
        """The variables of one area, in declaration order."""
        return [v for v in self.variables.values() if v.area is area]

    def in_area_output(self) -> list[Variable]:
        """The output variables (their initial values are their safe values)."""
        return self.in_area(Area.OUTPUT)

    def snapshot(self) -> dict[str, tuple[Any, int, float]]:
        """Copy of every value as ``name -> (value, quality, timestamp_s)``.

        Called on the cycle thread between cycles; the result is immutable from the
        cycle's point of view, so the HMI can read it from another thread.
        """
        return {
            name: (v.snapshot_value(), int(v.quality), v.timestamp_s)
            for name, v in self.variables.items()
        }
