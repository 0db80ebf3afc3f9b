"""The base of every PLCopen motion block: the ``Axis`` it acts on.

In PLCopen the axis is a ``VAR_IN_OUT Axis : AXIS_REF``; a YAML block names it in its
``Axis`` parameter (an entry of the project's ``axes:``), and the PLC binds the block
to that axis when it is built. The binding is fixed: ``Axis`` cannot be changed while
the PLC runs. Called from Structured Text, the block gets an ``AXIS_REF`` structure in
``Axis`` at each call and finds the axis its ``AxisName`` names among the axes of the
task (``CycleContext.axes``).
"""

from __future__ import annotations

from typing import Any

from runtime.errors import OutOfRangeError
from runtime.function_block import CycleContext, FunctionBlock, Param
from runtime.iec_types import IecType
from runtime.motion.axis import McAxis

AXIS_NAME_FIELD = "f_AXISNAME"
"""Attribute of the ``AxisName`` field of an ``AXIS_REF`` compiled from ST."""


class AxisBlock(FunctionBlock):
    """A block bound to one :class:`~runtime.motion.axis.McAxis`."""

    Axis = Param[str](IecType.STRING, default="", required=True,
                      doc="name of the axis (a key of the project's axes: section)")

    def setup(self) -> None:
        self._axis: McAxis | None = getattr(self, "_axis", None)

    def bind_axis(self, axis: McAxis) -> None:
        """Act on ``axis`` from now on (the PLC builder calls this)."""
        self._axis = axis

    @property
    def axis(self) -> McAxis | None:
        """The bound axis (None until bound: the block then reports ``NO_AXIS``)."""
        return self._axis

    def axis_of(self, ctx: CycleContext) -> McAxis | None:
        """The axis of this call: the bound one, else the one the ``AXIS_REF`` given by
        Structured Text names in this task (None: ``NO_AXIS``)."""
        if self._axis is not None:
            return self._axis
        name = getattr(self.__dict__.get("Axis"), AXIS_NAME_FIELD, None)
        found = ctx.axes.get(name) if isinstance(name, str) else None
        return found if isinstance(found, McAxis) else None

    def validate_param(self, key: str, value: Any) -> Any:
        if key != "Axis":
            return super().validate_param(key, value)
        checked = type(self).Axis.check(value)
        if checked != self.Axis:
            raise OutOfRangeError("Axis: the axis of a motion block is fixed when the PLC "
                                  "is built")
        return checked
