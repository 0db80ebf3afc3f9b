"""IEC 61131-3 counters CTU, CTD and CTUD, with typed variants.

``CU`` and ``CD`` count on their rising edges (the standard's ``R_EDGE`` inputs); the
edge memories are updated at every call, also while ``R`` or ``LD`` hold the counter,
and start FALSE, so an input already TRUE at the first call counts once. ``CV``
saturates at the limits of its type (it never wraps). Priorities as in the standard:
CTU ``R`` over counting; CTD ``LD`` over counting; CTUD ``R`` over ``LD`` over
counting, and simultaneous up and down edges cancel.

The plain names count in INT (16 bit) as the standard's CTU/CTD/CTUD; ``_DINT``,
``_LINT``, ``_UDINT`` and ``_ULINT`` variants count in those types.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from function_blocks.standard.standard_block import StandardBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType


class _Counter(StandardBlock):
    """Shared state of the counters: type limits of ``CV`` and edge memories."""

    def setup(self) -> None:
        """Read the counting range from the ``CV`` declaration; clear edge memories."""
        cv_dtype: Any = type(self).ports()["CV"].iec_type.dtype
        info = np.iinfo(cv_dtype)
        self._cv_min = int(info.min)
        self._cv_max = int(info.max)
        self._prev_cu = False
        self._prev_cd = False

    def _clamp(self, value: int) -> int:
        return min(max(value, self._cv_min), self._cv_max)


class CTU(_Counter):
    """Up counter: ``CV`` counts rising edges of ``CU``; ``Q := CV >= PV``; ``R`` clears."""

    CU = Input[bool](IecType.BOOL, doc="count up on the rising edge")
    R = Input[bool](IecType.BOOL, doc="reset CV to 0 (priority)")
    PV = Input[int](IecType.INT, doc="preset value")
    Q = Output[bool](IecType.BOOL, doc="CV >= PV")
    CV = Output[int](IecType.INT, doc="current count")

    def call(self, ctx: CycleContext) -> None:
        """Count one cycle."""
        cu = bool(self.CU)
        cu_edge = cu and not self._prev_cu
        self._prev_cu = cu
        cv = int(self.CV)
        if self.R:
            cv = 0
        elif cu_edge and cv < self._cv_max:
            cv += 1
        self.CV = self._clamp(cv)
        self.Q = int(self.PV) <= self.CV


class CTD(_Counter):
    """Down counter: ``LD`` loads ``PV``; rising edges of ``CD`` count down; ``Q := CV <= 0``."""

    CD = Input[bool](IecType.BOOL, doc="count down on the rising edge")
    LD = Input[bool](IecType.BOOL, doc="load CV with PV (priority)")
    PV = Input[int](IecType.INT, doc="preset value")
    Q = Output[bool](IecType.BOOL, doc="CV <= 0")
    CV = Output[int](IecType.INT, doc="current count")

    def call(self, ctx: CycleContext) -> None:
        """Count one cycle."""
        cd = bool(self.CD)
        cd_edge = cd and not self._prev_cd
        self._prev_cd = cd
        cv = int(self.CV)
        if self.LD:
            cv = int(self.PV)
        elif cd_edge and cv > self._cv_min:
            cv -= 1
        self.CV = self._clamp(cv)
        self.Q = self.CV <= 0


class CTUD(_Counter):
    """Up-down counter: ``QU := CV >= PV``, ``QD := CV <= 0``; ``R`` over ``LD`` over counting."""

    CU = Input[bool](IecType.BOOL, doc="count up on the rising edge")
    CD = Input[bool](IecType.BOOL, doc="count down on the rising edge")
    R = Input[bool](IecType.BOOL, doc="reset CV to 0 (first priority)")
    LD = Input[bool](IecType.BOOL, doc="load CV with PV (second priority)")
    PV = Input[int](IecType.INT, doc="preset value")
    QU = Output[bool](IecType.BOOL, doc="CV >= PV")
    QD = Output[bool](IecType.BOOL, doc="CV <= 0")
    CV = Output[int](IecType.INT, doc="current count")

    def call(self, ctx: CycleContext) -> None:
        """Count one cycle."""
        cu = bool(self.CU)
        cd = bool(self.CD)
        cu_edge = cu and not self._prev_cu
        cd_edge = cd and not self._prev_cd
        self._prev_cu = cu
        self._prev_cd = cd
        cv = int(self.CV)
        if self.R:
            cv = 0
        elif self.LD:
            cv = int(self.PV)
        elif cu_edge and not cd_edge:
            if cv < self._cv_max:
                cv += 1
        elif cd_edge and not cu_edge and cv > self._cv_min:
            cv -= 1
        self.CV = self._clamp(cv)
        self.QU = int(self.PV) <= self.CV
        self.QD = self.CV <= 0


class CTU_DINT(CTU):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTU` counting in DINT."""

    PV = Input[int](IecType.DINT, doc="preset value")
    CV = Output[int](IecType.DINT, doc="current count")


class CTU_LINT(CTU):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTU` counting in LINT."""

    PV = Input[int](IecType.LINT, doc="preset value")
    CV = Output[int](IecType.LINT, doc="current count")


class CTU_UDINT(CTU):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTU` counting in UDINT."""

    PV = Input[int](IecType.UDINT, doc="preset value")
    CV = Output[int](IecType.UDINT, doc="current count")


class CTU_ULINT(CTU):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTU` counting in ULINT."""

    PV = Input[int](IecType.ULINT, doc="preset value")
    CV = Output[int](IecType.ULINT, doc="current count")


class CTD_DINT(CTD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTD` counting in DINT."""

    PV = Input[int](IecType.DINT, doc="preset value")
    CV = Output[int](IecType.DINT, doc="current count")


class CTD_LINT(CTD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTD` counting in LINT."""

    PV = Input[int](IecType.LINT, doc="preset value")
    CV = Output[int](IecType.LINT, doc="current count")


class CTD_UDINT(CTD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTD` counting in UDINT."""

    PV = Input[int](IecType.UDINT, doc="preset value")
    CV = Output[int](IecType.UDINT, doc="current count")


class CTD_ULINT(CTD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTD` counting in ULINT."""

    PV = Input[int](IecType.ULINT, doc="preset value")
    CV = Output[int](IecType.ULINT, doc="current count")


class CTUD_DINT(CTUD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTUD` counting in DINT."""

    PV = Input[int](IecType.DINT, doc="preset value")
    CV = Output[int](IecType.DINT, doc="current count")


class CTUD_LINT(CTUD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTUD` counting in LINT."""

    PV = Input[int](IecType.LINT, doc="preset value")
    CV = Output[int](IecType.LINT, doc="current count")


class CTUD_UDINT(CTUD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTUD` counting in UDINT."""

    PV = Input[int](IecType.UDINT, doc="preset value")
    CV = Output[int](IecType.UDINT, doc="current count")


class CTUD_ULINT(CTUD):  # noqa: N801 - IEC 61131-3 name
    """:class:`CTUD` counting in ULINT."""

    PV = Input[int](IecType.ULINT, doc="preset value")
    CV = Output[int](IecType.ULINT, doc="current count")
