"""IEC 61131-3 timers TON, TOF and TP on the task clock.

Time is ``TIME`` stored as LREAL seconds and comes only from ``CycleContext.now_s``:
a timer samples its input once per call, so an edge is seen at the first cycle whose
input shows it and all durations are measured between cycle times. A preset ``PT``
below 0 s (or NaN) counts as 0 s. Elapsed time is compared with ``PT`` with a 1 ns
tolerance (:data:`TIME_TOLERANCE_S`) to absorb float rounding of the clock.
"""

from __future__ import annotations

from function_blocks.standard.standard_block import TIME_TOLERANCE_S, StandardBlock, preset_s
from runtime.function_block import CycleContext, Input, Output
from runtime.iec_types import IecType


class TON(StandardBlock):
    """On-delay timer.

    While ``IN`` is TRUE, ``ET`` counts up from the cycle at which ``IN`` rose, and
    ``Q`` becomes TRUE once ``ET >= PT``; ``ET`` then stays at ``PT``. When ``IN`` is
    FALSE, ``Q`` is FALSE and ``ET`` is 0. With ``PT = 0``, ``Q`` follows ``IN``. An
    ``IN`` already TRUE at the first call starts timing at that call.
    """

    IN = Input[bool](IecType.BOOL, doc="timing runs while TRUE")
    PT = Input[float](IecType.TIME, minimum=0.0, unit="s", doc="preset on-delay")
    Q = Output[bool](IecType.BOOL, doc="TRUE once IN has been TRUE for PT")
    ET = Output[float](IecType.TIME, unit="s", doc="elapsed time, at most PT")

    def setup(self) -> None:
        """Clear the timing state."""
        self._running = False
        self._start_s = 0.0

    def call(self, ctx: CycleContext) -> None:
        """Update ``Q`` and ``ET`` from ``IN`` at ``ctx.now_s``."""
        if not self.IN:
            self._running = False
            self.Q = False
            self.ET = 0.0
            return
        pt = preset_s(self.PT)
        if not self._running:
            self._running = True
            self._start_s = ctx.now_s
        elapsed = ctx.now_s - self._start_s
        if elapsed >= pt - TIME_TOLERANCE_S:
            self.Q = True
            self.ET = pt
        else:
            self.Q = False
            self.ET = max(elapsed, 0.0)


class TOF(StandardBlock):
    """Off-delay timer.

    ``Q`` is TRUE while ``IN`` is TRUE, and stays TRUE for ``PT`` after ``IN`` falls;
    ``ET`` counts from the falling edge and then stays at ``PT`` until ``IN`` rises
    again, which sets ``ET`` back to 0. A pulse of ``IN`` that comes back before ``PT``
    restarts nothing: ``Q`` simply stays TRUE. With ``PT = 0``, ``Q`` follows ``IN``.
    """

    IN = Input[bool](IecType.BOOL, doc="Q is held TRUE while TRUE and PT after")
    PT = Input[float](IecType.TIME, minimum=0.0, unit="s", doc="preset off-delay")
    Q = Output[bool](IecType.BOOL, doc="IN stretched by PT after its falling edge")
    ET = Output[float](IecType.TIME, unit="s", doc="time since IN fell, at most PT")

    def setup(self) -> None:
        """Clear the timing state and the edge memory."""
        self._running = False
        self._start_s = 0.0
        self._prev_in = False

    def call(self, ctx: CycleContext) -> None:
        """Update ``Q`` and ``ET`` from ``IN`` at ``ctx.now_s``."""
        in_now = bool(self.IN)
        if in_now:
            self._running = False
            self.Q = True
            self.ET = 0.0
        else:
            if self._prev_in:
                self._running = True
                self._start_s = ctx.now_s
            if self._running:
                pt = preset_s(self.PT)
                elapsed = ctx.now_s - self._start_s
                if elapsed >= pt - TIME_TOLERANCE_S:
                    self._running = False
                    self.Q = False
                    self.ET = pt
                else:
                    self.Q = True
                    self.ET = max(elapsed, 0.0)
        self._prev_in = in_now


class TP(StandardBlock):
    """Pulse timer.

    A rising edge of ``IN`` while no pulse runs starts a pulse: ``Q`` is TRUE for
    exactly ``PT`` (at the cycles whose time is in ``[start, start + PT)``) whatever
    ``IN`` does meanwhile; edges during the pulse are ignored (not retriggerable).
    ``ET`` counts during the pulse, then stays at ``PT`` while ``IN`` is TRUE and
    returns to 0 once the pulse is over and ``IN`` is FALSE. A rising edge in the
    cycle where a pulse ends starts the next one. ``PT = 0`` gives a pulse of zero
    length: ``Q`` stays FALSE. An ``IN`` already TRUE at the first call is an edge.
    """

    IN = Input[bool](IecType.BOOL, doc="a rising edge starts a pulse")
    PT = Input[float](IecType.TIME, minimum=0.0, unit="s", doc="pulse length")
    Q = Output[bool](IecType.BOOL, doc="the pulse")
    ET = Output[float](IecType.TIME, unit="s", doc="time since the pulse started, at most PT")

    def setup(self) -> None:
        """Clear the pulse state and the edge memory."""
        self._running = False
        self._start_s = 0.0
        self._prev_in = False

    def call(self, ctx: CycleContext) -> None:
        """Update ``Q`` and ``ET`` from ``IN`` at ``ctx.now_s``."""
        in_now = bool(self.IN)
        rising = in_now and not self._prev_in
        self._prev_in = in_now
        pt = preset_s(self.PT)
        if self._running:
            self._advance(ctx.now_s - self._start_s, pt)
        if not self._running and rising:
            self._start_s = ctx.now_s
            self._running = True
            self._advance(0.0, pt)
        if not self._running and not in_now:
            self.ET = 0.0

    def _advance(self, elapsed_s: float, pt_s: float) -> None:
        if elapsed_s >= pt_s - TIME_TOLERANCE_S:
            self._running = False
            self.Q = False
            self.ET = pt_s
        else:
            self.Q = True
            self.ET = max(elapsed_s, 0.0)
