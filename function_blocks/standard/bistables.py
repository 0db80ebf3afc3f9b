"""IEC 61131-3 bistables SR (set dominant) and RS (reset dominant)."""

from __future__ import annotations

from function_blocks.standard.standard_block import StandardBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType


class SR(StandardBlock):
    """Set-dominant latch: ``Q1 := S1 OR (NOT R AND Q1)``."""

    S1 = Input[bool](IecType.BOOL, doc="set (wins over R)")
    R = Input[bool](IecType.BOOL, doc="reset")
    Q1 = Output[bool](IecType.BOOL, doc="latched state")

    def call(self, ctx: CycleContext) -> None:
        """Update the latch."""
        self.Q1 = bool(self.S1) or (not self.R and bool(self.Q1))


class RS(StandardBlock):
    """Reset-dominant latch: ``Q1 := NOT R1 AND (S OR Q1)``."""

    S = Input[bool](IecType.BOOL, doc="set")
    R1 = Input[bool](IecType.BOOL, doc="reset (wins over S)")
    Q1 = Output[bool](IecType.BOOL, doc="latched state")

    def call(self, ctx: CycleContext) -> None:
        """Update the latch."""
        self.Q1 = not self.R1 and (bool(self.S) or bool(self.Q1))
