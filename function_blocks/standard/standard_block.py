"""Common base of the IEC 61131-3 standard blocks: cold-start reset of outputs and state."""

from __future__ import annotations

import math

from runtime.function_block import FunctionBlock

#: Tolerance (s) when comparing elapsed time with a preset. Task clocks add a float
#: interval each cycle, so an elapsed 0.05 s may come out as 0.04999999999999999; a
#: nanosecond is far below any PLC cycle and far above that rounding.
TIME_TOLERANCE_S = 1e-9


class StandardBlock(FunctionBlock):
    """A standard block whose internal state lives in :meth:`setup`.

    :meth:`reset` (cold start) returns the outputs to their initial values and the
    internal state (edge memories, timer start) to its state before the first call;
    inputs are left alone, as they are rewritten by the task every cycle.
    """

    def reset(self) -> None:
        """Return outputs and internal state to their values before the first call."""
        for port in self.ports_of("output").values():
            self.__dict__[port.name] = port.initial_value()
        self.setup()


def preset_s(pt: float) -> float:
    """A preset time (s) as used by the timers: negative or NaN presets count as 0 s."""
    value = float(pt)
    if math.isnan(value) or value < 0.0:
        return 0.0
    return value
