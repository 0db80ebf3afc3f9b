"""IEC 61131-3 edge detectors R_TRIG and F_TRIG.

Both remember the previous ``CLK`` as FALSE before the first call (the standard's
initial memory), so ``R_TRIG`` fires on the first call when ``CLK`` is already TRUE,
and ``F_TRIG`` does not fire on the first call when ``CLK`` is FALSE.
"""

from __future__ import annotations

from function_blocks.standard.standard_block import StandardBlock
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType


class R_TRIG(StandardBlock):  # noqa: N801 - IEC 61131-3 name
    """Rising-edge detector: ``Q`` is TRUE for the one call where ``CLK`` went TRUE."""

    CLK = Input[bool](IecType.BOOL, doc="watched signal")
    Q = Output[bool](IecType.BOOL, doc="one-call pulse on the rising edge of CLK")

    def setup(self) -> None:
        """Clear the edge memory."""
        self._prev_clk = False

    def call(self, ctx: CycleContext) -> None:
        """Compare ``CLK`` with its value at the previous call."""
        clk = bool(self.CLK)
        self.Q = clk and not self._prev_clk
        self._prev_clk = clk


class F_TRIG(StandardBlock):  # noqa: N801 - IEC 61131-3 name
    """Falling-edge detector: ``Q`` is TRUE for the one call where ``CLK`` went FALSE."""

    CLK = Input[bool](IecType.BOOL, doc="watched signal")
    Q = Output[bool](IecType.BOOL, doc="one-call pulse on the falling edge of CLK")

    def setup(self) -> None:
        """Clear the edge memory."""
        self._prev_clk = False

    def call(self, ctx: CycleContext) -> None:
        """Compare ``CLK`` with its value at the previous call."""
        clk = bool(self.CLK)
        self.Q = self._prev_clk and not clk
        self._prev_clk = clk
