"""Function-block base class: declared inputs, outputs and parameters, one call per cycle.

A block never does I/O, sleeps or reads the wall clock: time comes from the task in a
:class:`CycleContext`, so the same block runs on the real and the virtual clock.

Ports are declared as class attributes::

    class Scale(FunctionBlock):
        IN = Input[float](IecType.LREAL)
        OUT = Output[float](IecType.LREAL)
        K = Param[float](IecType.LREAL, default=1.0, minimum=0.0)

        def call(self, ctx: CycleContext) -> None:
            self.OUT = self.IN * self.K

Before each call the task copies the wired process-image variables into the inputs;
after it, it copies the outputs back. Array ports (``shape=(25,)``) are preallocated
numpy arrays that the block updates in place.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, Self, TypeVar, overload

import numpy as np

from runtime.errors import OutOfRangeError
from runtime.faults import Fault, Severity
from runtime.iec_types import IecType
from runtime.process_image import Quality
from runtime.value_check import finite_problem, range_problem

T = TypeVar("T")


@dataclass
class CycleContext:
    """What a block knows of time, given by its task each cycle.

    Attributes
    ----------
    now_s
        Task clock time (s) at the start of this cycle.
    dt_s
        Task interval (s).
    cycle
        Number of this cycle, counted from 0 at start.
    report
        Callback the block calls to raise a fault with the PLC.
    axes
        The PLCopen axes cycled in this task, by name: where a motion block called from
        Structured Text (``Axis := winch1``) finds its axis.
    """

    now_s: float = 0.0
    dt_s: float = 0.01
    cycle: int = 0
    report: Callable[[Fault], None] = field(default=lambda fault: None)
    axes: Mapping[str, Any] = field(default_factory=dict)


class Port(Generic[T]):
    """Declaration of one input, output or parameter of a block.

    Parameters
    ----------
    iec_type
        Element type.
    shape
        ``()`` for a scalar, ``(n,)`` for an array. ``None`` means that the shape is
        taken from the wired variable (a block that works on any channel count).
    default
        Initial value.
    minimum, maximum
        Limits, checked when the value is set from YAML or the HMI (parameters).
    unit
        Unit text for documentation and the HMI.
    doc
        One line that says what the port is.
    choices
        For a STRING port: the only values it takes (checked from YAML and the HMI,
        listed by the HMI).
    allow_nonfinite
        A REAL/LREAL port refuses NaN and infinities from outside unless this is set.
    """

    kind = "port"

    def __init__(
        self,
        iec_type: IecType,
        *,
        shape: tuple[int, ...] | None = (),
        default: Any = None,
        minimum: float | None = None,
        maximum: float | None = None,
        unit: str = "",
        doc: str = "",
        required: bool = False,
        choices: tuple[str, ...] | None = None,
        allow_nonfinite: bool = False,
    ) -> None:
        if choices is not None and iec_type is not IecType.STRING:
            raise TypeError(f"choices are for STRING ports, not {iec_type.value}")
        self.iec_type = iec_type
        self.shape = shape
        self.default = default
        self.minimum = minimum
        self.maximum = maximum
        self.unit = unit
        self.doc = doc
        self.required = required
        self.choices = choices
        self.allow_nonfinite = allow_nonfinite
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, obj: None, owner: type) -> Self: ...
    @overload
    def __get__(self, obj: object, owner: type) -> T: ...
    def __get__(self, obj: object | None, owner: type) -> Any:
        if obj is None:
            return self
        return obj.__dict__[self.name]

    def __set__(self, obj: object, value: T) -> None:
        obj.__dict__[self.name] = value

    def initial_value(self, shape: tuple[int, ...] | None = None) -> Any:
        """A fresh initial value, a numpy array for array ports."""
        shp = self.shape if self.shape is not None else shape
        if shp:
            arr = np.zeros(shp, dtype=self.iec_type.dtype)
            if self.default is not None:
                arr[...] = self.default
            return arr
        if self.default is not None:
            return self.default
        if self.iec_type is IecType.BOOL:
            return False
        if self.iec_type is IecType.STRING:
            return ""
        return 0.0 if self.iec_type.is_real else 0

    def check(self, value: Any) -> Any:
        """Convert and check a value given from outside (YAML, HMI).

        Raises
        ------
        ValueError
            Naming what was expected and what was found.
        """
        if self.shape:
            try:
                arr = np.asarray(value)
                if arr.shape != self.shape:
                    raise ValueError(
                        f"expected an array of shape {self.shape}, found {arr.shape}")
                elements = [self._check_scalar(v) for v in arr.ravel().tolist()]
            except RecursionError:
                raise ValueError(f"expected an array of shape {self.shape}") from None
            return np.asarray(elements, dtype=self.iec_type.dtype).reshape(self.shape)
        return self._check_scalar(value)

    def _check_scalar(self, value: Any) -> Any:
        v = self.iec_type.coerce(value)
        if isinstance(v, str):
            if self.choices is not None and v not in self.choices:
                allowed = ", ".join(repr(c) for c in self.choices)
                raise ValueError(f"expected one of {allowed}, found {v!r}")
            return v
        problem = None if self.allow_nonfinite else finite_problem(v)
        problem = problem or range_problem(v, self.minimum, self.maximum)
        if problem is not None:
            raise OutOfRangeError(problem)
        return v


class Input(Port[T]):
    """A block input, written by the task from a variable before each call."""

    kind = "input"


class Output(Port[T]):
    """A block output, copied by the task to a variable after each call."""

    kind = "output"


class Param(Port[T]):
    """A parameter: set from YAML at build time, writable from the HMI within limits."""

    kind = "param"


class FunctionBlock:
    """Base class of every function block.

    Subclasses declare :class:`Input`, :class:`Output` and :class:`Param` class
    attributes and implement :meth:`call`. They may override :meth:`setup` (after
    parameters are set, before the first cycle) and :meth:`reset` (on cold start).

    Parameters
    ----------
    name
        Instance name from the project.
    params
        Parameter values by name; checked against the declarations.
    shapes
        Shapes of ports declared with ``shape=None``, from the wired variables.

    Raises
    ------
    ValueError
        For an unknown parameter or one outside its declared limits.
    """

    def __init__(
        self,
        name: str = "",
        params: dict[str, Any] | None = None,
        shapes: dict[str, tuple[int, ...]] | None = None,
    ) -> None:
        self.name = name or type(self).__name__
        self.task_interval_s: float | None = None
        """Interval (s) of the task that calls this block, set when the task is built
        (None outside a task); lets a block check a parameter against its sample rate
        before its first call. In a cycle, use ``ctx.dt_s``."""
        self.input_qualities: dict[str, Quality] = {}
        shapes = shapes or {}
        for port in self.ports().values():
            self.__dict__[port.name] = port.initial_value(shapes.get(port.name))
        declared = self.ports_of("param")
        for key, value in (params or {}).items():
            if key not in declared:
                raise ValueError(
                    f"unknown parameter {key!r} of {type(self).__name__}; "
                    f"expected one of {sorted(declared)}"
                )
            try:
                self.__dict__[key] = declared[key].check(value)
            except ValueError as err:
                raise type(err)(f"{key}: {err}") from None
        self.setup()

    @classmethod
    def ports(cls) -> dict[str, Port[Any]]:
        """All declared ports by name, inherited ones first."""
        out: dict[str, Port[Any]] = {}
        for klass in reversed(cls.__mro__):
            for key, value in vars(klass).items():
                if isinstance(value, Port):
                    out[key] = value
        return out

    @classmethod
    def ports_of(cls, kind: str) -> dict[str, Port[Any]]:
        """Declared ports of one kind: ``"input"``, ``"output"`` or ``"param"``."""
        return {k: p for k, p in cls.ports().items() if p.kind == kind}

    def setup(self) -> None:
        """Prepare state after parameters are set (allocate buffers, design filters)."""

    def reset(self) -> None:
        """Return to the state at start (cold start)."""
        self.setup()

    def call(self, ctx: CycleContext) -> None:
        """Run one cycle. Must not block, sleep or do I/O."""
        raise NotImplementedError

    def input_quality(self, port: str) -> Quality:
        """Quality of the variable wired to an input at this cycle's latch."""
        return self.input_qualities.get(port, Quality.GOOD)

    def validate_param(self, key: str, value: Any) -> Any:
        """Check a proposed parameter value by this block's own rules, changing nothing.

        The check an operator's write gets before it is acknowledged: the port's
        declaration (type, limits, finiteness, choices, array elements), then the
        block's own rules, the same as at load time. By default these run on a copy
        of the block: :meth:`on_param_changed` when the block defines it (that is
        where a running block checks a new value), else :meth:`setup`. Override for a
        cheaper check.

        Returns
        -------
        The converted value, ready for :meth:`set_param`.

        Raises
        ------
        ValueError
            Naming the parameter, what was expected and what was found.
        """
        declared = self.ports_of("param")
        if key not in declared:
            raise ValueError(f"unknown parameter {key!r} of {type(self).__name__}")
        try:
            checked = declared[key].check(value)
        except ValueError as err:
            raise type(err)(f"{key}: {err}") from None  # OutOfRangeError stays one
        trial = copy.deepcopy(self)
        trial.__dict__[key] = checked
        try:
            if type(self).on_param_changed is FunctionBlock.on_param_changed:
                trial.setup()
            else:
                trial.on_param_changed(key)
        except Exception as err:  # the block's own rule (or a bug in it) refuses the value
            text = str(err)
            if not isinstance(err, ValueError):
                text = f"{type(err).__name__}: {text}"
            # The type fitted (the port checked it): the block refuses the value itself.
            raise OutOfRangeError(text if text.startswith(key) else f"{key}: {text}") from None
        return checked

    def set_param(self, key: str, value: Any) -> None:
        """Change a parameter within its declared limits (between cycles).

        Raises
        ------
        ValueError
            For an unknown parameter or a value outside its limits; the block's
            :meth:`on_param_changed` restores the previous value when it refuses.
        """
        declared = self.ports_of("param")
        if key not in declared:
            raise ValueError(f"unknown parameter {key!r} of {type(self).__name__}")
        self.__dict__[key] = declared[key].check(value)
        self.on_param_changed(key)

    def on_param_changed(self, key: str) -> None:
        """Hook for blocks that derive state from a parameter (a filter's cutoff)."""

    def fault(self, ctx: CycleContext, code: str, message: str,
              severity: Severity = Severity.ERROR) -> None:
        """Raise a fault with the PLC, tagged with this block's name and the cycle."""
        ctx.report(Fault(self.name, code, message, severity, ctx.now_s, ctx.cycle))
