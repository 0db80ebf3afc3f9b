"""The state transfer of an online change: what a new block instance takes from the old.

A block kept across an online change whose class changed (its ST code was edited, its
Python module reloaded) is a new instance of the new class, made off the cycle thread;
at the switch it takes the old instance's state, variable by variable, by name:

- a value whose type is the same, or widens (an integer into a wider integer or a
  real, REAL into LREAL), is copied (an array of the same shape and element kind, a
  standard block instance of the same class: moved, not copied, since the old instance
  is dropped right after);
- an instance of a block or a STRUCT whose type was recompiled (same name, new class)
  is transferred the same way, field by field;
- anything else (a narrowing, another shape, a new variable) keeps the new instance's
  initial value and is listed as *initialised*.

A port's type is its declared IEC type; an internal variable's (ST ``VAR``, a Python
block's attribute) is judged from its value: integer, real, boolean, string, array
length, block or struct type. The plan is made off the cycle thread
(:func:`plan_transfer`); :meth:`StateTransfer.apply` is what the cycle thread runs: a
few dictionary stores per variable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from runtime.function_block import FunctionBlock, Port
from runtime.iec_types import IecType

_OWN_ATTRIBUTES = frozenset({"name", "task_interval_s", "input_qualities"})
"""Attributes every block sets for itself; never transferred."""

_SIGNED = (IecType.SINT, IecType.INT, IecType.DINT, IecType.LINT)
_UNSIGNED = (IecType.USINT, IecType.UINT, IecType.UDINT, IecType.ULINT)
_BITS = (IecType.BYTE, IecType.WORD, IecType.DWORD)


def widens(old: IecType, new: IecType) -> bool:
    """Whether every value of ``old`` is a value of ``new`` (IEC implicit conversion)."""
    if old is new:
        return True
    if old.is_integer and new in (IecType.REAL, IecType.LREAL):
        return old.size_bits < new.size_bits or new is IecType.LREAL
    if old is IecType.REAL:
        return new is IecType.LREAL
    for family in (_SIGNED, _UNSIGNED, _BITS):
        if old in family and new in family:
            return family.index(old) < family.index(new)
    if old in _UNSIGNED and new in _SIGNED:
        return old.size_bits < new.size_bits
    if old in _BITS and new in _UNSIGNED:
        return old.size_bits <= new.size_bits
    return False


class StepKind(Enum):
    """How one variable goes from the old instance to the new."""

    MOVE = "move"
    """The old value object itself (the old instance is dropped)."""
    TO_FLOAT = "to_float"
    """An integer into a real."""
    CAST_ARRAY = "cast_array"
    """A numpy array into the new (wider) element type, same shape."""
    NESTED = "nested"
    """A block or struct instance whose type was recompiled: field by field."""


@dataclass(frozen=True)
class TransferStep:
    """One variable's transfer.

    Attributes
    ----------
    name
        The key in the instance's ``__dict__`` (or a struct's slot).
    kind
        How it is carried over.
    nested
        For :attr:`StepKind.NESTED`, the plan of the inner instance.
    """

    name: str
    kind: StepKind
    nested: StateTransfer | None = None


@dataclass
class StateTransfer:
    """The plan of one instance's transfer, and what it left at its initial value.

    Attributes
    ----------
    steps
        What :meth:`apply` carries over.
    initialised
        ``name: reason`` of the variables left at the new instance's initial value.
    dropped
        The old instance's variables the new one does not have.
    """

    steps: list[TransferStep] = field(default_factory=list)
    initialised: dict[str, str] = field(default_factory=dict)
    dropped: list[str] = field(default_factory=list)

    @property
    def copied(self) -> list[str]:
        """The variables carried over."""
        return [s.name for s in self.steps]

    def apply(self, old: Any, new: Any) -> None:
        """Carry the old instance's present values into the new one (cycle thread)."""
        for step in self.steps:
            value = _get(old, step.name)
            if step.kind is StepKind.MOVE:
                _put(new, step.name, value)
            elif step.kind is StepKind.TO_FLOAT:
                _put(new, step.name, float(value))
            elif step.kind is StepKind.CAST_ARRAY:
                target = _get(new, step.name)
                np.copyto(target, value, casting="safe")
            else:
                assert step.nested is not None
                step.nested.apply(value, _get(new, step.name))

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form (the change set's ``state``)."""
        return {"copied": self.copied, "initialised": dict(self.initialised),
                "dropped": list(self.dropped)}


def plan_transfer(old: Any, new: Any, keep: frozenset[str] = frozenset()) -> StateTransfer:
    """The transfer from ``old`` (a block, or a struct or globals object) into ``new``.

    Parameters
    ----------
    old, new
        The running instance and its replacement (same name, any class).
    keep
        Names the new instance keeps as it is (parameters the project changed: the
        project's new value wins over the running one).
    """
    plan = StateTransfer()
    old_vars, new_vars = _variables(old), _variables(new)
    old_ports = _ports(old)
    new_ports = _ports(new)
    for name, new_value in new_vars.items():
        if name in keep:
            continue
        if name not in old_vars:
            plan.initialised[name] = "new variable"
            continue
        old_value = old_vars[name]
        if name in old_ports and name in new_ports:
            step, reason = _port_step(name, old_ports[name], new_ports[name], old_value,
                                      new_value)
        else:
            step, reason = _value_step(name, old_value, new_value)
        if step is None:
            plan.initialised[name] = reason
        else:
            plan.steps.append(step)
    plan.dropped = [n for n in old_vars if n not in new_vars]
    return plan


def _variables(obj: Any) -> dict[str, Any]:
    slots = getattr(type(obj), "__slots__", None)
    if slots is not None and not hasattr(obj, "__dict__"):
        return {s: getattr(obj, s) for s in slots}
    return {k: v for k, v in vars(obj).items() if k not in _OWN_ATTRIBUTES}


def _ports(obj: Any) -> dict[str, Port[Any]]:
    return obj.ports() if isinstance(obj, FunctionBlock) else {}


def _get(obj: Any, name: str) -> Any:
    d = getattr(obj, "__dict__", None)
    return d[name] if d is not None else getattr(obj, name)


def _put(obj: Any, name: str, value: Any) -> None:
    d = getattr(obj, "__dict__", None)
    if d is not None:
        d[name] = value
    else:
        setattr(obj, name, value)


def _port_step(name: str, old: Port[Any], new: Port[Any], old_value: Any, new_value: Any
               ) -> tuple[TransferStep | None, str]:
    if not widens(old.iec_type, new.iec_type):
        return None, f"{old.iec_type.value} -> {new.iec_type.value} does not widen"
    if isinstance(new_value, np.ndarray):
        if not isinstance(old_value, np.ndarray) or old_value.shape != new_value.shape:
            return None, "array shape changed"
        kind = StepKind.MOVE if old_value.dtype == new_value.dtype else StepKind.CAST_ARRAY
        return TransferStep(name, kind), ""
    if new.iec_type.is_real and not old.iec_type.is_real:
        return TransferStep(name, StepKind.TO_FLOAT), ""
    return TransferStep(name, StepKind.MOVE), ""


def _kind(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "bool"
    if isinstance(value, int | np.integer):
        return "int"
    if isinstance(value, float | np.floating):
        return "real"
    if isinstance(value, str):
        return "string"
    return type(value).__name__


def _value_step(name: str, old: Any, new: Any) -> tuple[TransferStep | None, str]:
    """The step for an internal variable, judged from its values."""
    if isinstance(new, np.ndarray):
        if not isinstance(old, np.ndarray) or old.shape != new.shape:
            return None, "array shape changed"
        if old.dtype == new.dtype:
            return TransferStep(name, StepKind.MOVE), ""
        if np.can_cast(old.dtype, new.dtype, casting="safe"):
            return TransferStep(name, StepKind.CAST_ARRAY), ""
        return None, f"array element type {old.dtype} -> {new.dtype} does not widen"
    if isinstance(new, list):
        if not isinstance(old, list) or len(old) != len(new):
            return None, "array length changed"
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            step, reason = _value_step(name, a, b)
            if step is None or step.kind is not StepKind.MOVE:
                return None, f"element {i}: {reason or 'element type changed'}"
        return TransferStep(name, StepKind.MOVE), ""
    ko, kn = _kind(old), _kind(new)
    if ko in ("bool", "int", "real", "string") or kn in ("bool", "int", "real", "string"):
        if ko == kn:
            return TransferStep(name, StepKind.MOVE), ""
        if ko == "int" and kn == "real":
            return TransferStep(name, StepKind.TO_FLOAT), ""
        return None, f"{ko} -> {kn} does not widen"
    if type(old) is type(new):
        return TransferStep(name, StepKind.MOVE), ""
    if type(old).__name__ == type(new).__name__ and (
            isinstance(new, FunctionBlock) or hasattr(type(new), "__slots__")):
        return TransferStep(name, StepKind.NESTED, plan_transfer(old, new)), ""
    return None, f"{type(old).__name__} -> {type(new).__name__}"
