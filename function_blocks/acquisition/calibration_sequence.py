"""The self-calibration pattern as a PLC sequence: move, settle, average, record, repeat.

Wired between the acquisition block (calibrated field, validity) and the motion axis
(EE target in, FK position and ``in_position`` out). On a rising edge of ``start`` the
block walks the serpentine grid of :func:`grid_pattern` around the EE position it
starts from (or a configured centre): at each position it commands the target, waits
for the axis to be in position, lets the field settle for ``settle_s`` and records
every cycle of ``dwell_s`` (EE feedback and field). The recorded samples are what
``plc calibrate`` fits (:meth:`CalibrationSequence.recording`); the block itself does
no fitting and no I/O.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from function_blocks.magnetics.calibration_pattern import grid_pattern
from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class SequenceState(IntEnum):
    """Where the sequence is (the ``state`` output)."""

    IDLE = 0
    MOVING = 1
    SETTLING = 2
    AVERAGING = 3
    DONE = 4
    ERROR = 5


class CalibrationSequence(FunctionBlock):
    """Drive the array through the calibration pattern and record the field.

    Inputs
    ------
    start : BOOL
        Rising edge starts (or restarts) the pattern.
    field_mT : LREAL (n,)
        Field of the array (the acquisition block's output, not low-passed).
    valid : BOOL (n,)
        Channel validity; invalid samples are recorded as nan.
    ee_x_mm, ee_y_mm : LREAL
        Array position from the drive feedback (FK).
    in_position : BOOL
        The axis is at rest on its target.

    Outputs
    -------
    target_x_mm, target_y_mm : LREAL
        EE target for the axis (the EE feedback while idle, so nothing moves).
    state : INT
        :class:`SequenceState`.
    position, positions : INT
        Current position (1-based) and the pattern's count.
    progress_pct : LREAL
        Share of the pattern done.
    busy, done, error : BOOL
        Running; finished with every position recorded; stopped on a timeout.
    """

    start = Input[bool](IecType.BOOL, doc="rising edge starts the pattern")
    field_mT = Input[np.ndarray](IecType.LREAL, shape=None, unit="mT", doc="array field")
    valid = Input[np.ndarray](IecType.BOOL, shape=None, default=True, doc="channel usable")
    ee_x_mm = Input[float](IecType.LREAL, unit="mm", doc="EE x from the drive feedback")
    ee_y_mm = Input[float](IecType.LREAL, unit="mm", doc="EE y from the drive feedback")
    in_position = Input[bool](IecType.BOOL, doc="axis at rest on its target")

    target_x_mm = Output[float](IecType.LREAL, unit="mm", doc="EE target x")
    target_y_mm = Output[float](IecType.LREAL, unit="mm", doc="EE target y")
    state = Output[int](IecType.INT, doc="SequenceState")
    position = Output[int](IecType.INT, doc="current position, 1-based")
    positions = Output[int](IecType.INT, doc="positions in the pattern")
    progress_pct = Output[float](IecType.LREAL, unit="%", doc="pattern done")
    busy = Output[bool](IecType.BOOL, doc="pattern running")
    done = Output[bool](IecType.BOOL, doc="pattern finished")
    error = Output[bool](IecType.BOOL, doc="pattern stopped on a timeout")

    half_width_mm = Param[float](IecType.LREAL, default=20.0, minimum=1.0, maximum=200.0,
                                 unit="mm", doc="half side of the square pattern")
    points_per_side = Param[int](IecType.INT, default=6, minimum=2, maximum=20,
                                 doc="positions per row and column")
    use_start_position = Param[bool](IecType.BOOL, default=True,
                                     doc="centre the pattern on the EE at start")
    centre_x_mm = Param[float](IecType.LREAL, default=0.0, unit="mm",
                               doc="pattern centre when use_start_position is false")
    centre_y_mm = Param[float](IecType.LREAL, default=0.0, unit="mm")
    settle_s = Param[float](IecType.LREAL, default=0.3, minimum=0.0, maximum=10.0, unit="s",
                            doc="wait after arriving before averaging")
    dwell_s = Param[float](IecType.LREAL, default=0.8, minimum=0.01, maximum=60.0, unit="s",
                           doc="averaging time per position")
    move_timeout_s = Param[float](IecType.LREAL, default=5.0, minimum=0.1, unit="s",
                                  doc="longest wait for in_position")

    def setup(self) -> None:
        """Reset the sequence; the recording buffers are sized at start."""
        self._prev_start = False
        self._pattern = np.zeros((0, 2))
        self._index = 0
        self._phase_start_s = 0.0
        self._target_set_cycle = 0
        self._t = np.zeros(0)
        self._ee = np.zeros((0, 2))
        self._field = np.zeros((0, 0))
        self._recorded = 0
        self._per_position = 0
        self._taken = 0
        self._state = SequenceState.IDLE
        self.state = int(SequenceState.IDLE)

    def recording(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Samples recorded so far: t_s (S,), ee_xy_mm (S, 2), field_mT (S, n), copies."""
        s = self._recorded
        return self._t[:s].copy(), self._ee[:s].copy(), self._field[:s].copy()

    def pattern(self) -> np.ndarray:
        """The positions of the running (or last) pattern, (K, 2) mm."""
        return self._pattern.copy()

    def call(self, ctx: CycleContext) -> None:
        """One cycle of the sequence; see the class docstring."""
        edge = bool(self.start) and not self._prev_start
        self._prev_start = bool(self.start)
        if edge:
            self._begin(ctx)
        state = self._state
        if state in (SequenceState.IDLE, SequenceState.DONE, SequenceState.ERROR):
            # Hold where the EE is: nothing moves unless the pattern runs.
            self.target_x_mm = float(self.ee_x_mm)
            self.target_y_mm = float(self.ee_y_mm)
            return
        elapsed = ctx.now_s - self._phase_start_s
        if state is SequenceState.MOVING:
            # in_position may still describe the previous target for a cycle or two.
            arrived = bool(self.in_position) and ctx.cycle - self._target_set_cycle >= 3
            if arrived:
                self._enter(SequenceState.SETTLING, ctx)
            elif elapsed > float(self.move_timeout_s):
                self._fail(ctx, f"the axis did not reach position {self._index + 1} "
                                f"({self._pattern[self._index, 0]:.1f}, "
                                f"{self._pattern[self._index, 1]:.1f}) mm within "
                                f"{float(self.move_timeout_s):g} s")
        elif state is SequenceState.SETTLING and elapsed >= float(self.settle_s):
            self._taken = 0
            self._enter(SequenceState.AVERAGING, ctx)
        if self._state is SequenceState.AVERAGING:
            self._record(ctx)
            self._taken += 1
            if self._taken >= self._per_position:
                self._next(ctx)
        self._publish()

    def _begin(self, ctx: CycleContext) -> None:
        if bool(self.use_start_position):
            centre = (float(self.ee_x_mm), float(self.ee_y_mm))
        else:
            centre = (float(self.centre_x_mm), float(self.centre_y_mm))
        self._pattern = grid_pattern(centre, float(self.half_width_mm),
                                     int(self.points_per_side))
        self._per_position = max(1, round(float(self.dwell_s) / ctx.dt_s))
        total = self._pattern.shape[0] * self._per_position
        n = int(np.size(self.field_mT))
        self._t = np.zeros(total)
        self._ee = np.zeros((total, 2))
        self._field = np.full((total, n), np.nan)
        self._recorded = 0
        self._index = 0
        self.positions = int(self._pattern.shape[0])
        self.done = False
        self.error = False
        self._command(ctx)

    def _command(self, ctx: CycleContext) -> None:
        self.target_x_mm = float(self._pattern[self._index, 0])
        self.target_y_mm = float(self._pattern[self._index, 1])
        self._target_set_cycle = ctx.cycle
        self._enter(SequenceState.MOVING, ctx)

    def _enter(self, state: SequenceState, ctx: CycleContext) -> None:
        self._state = state
        self._phase_start_s = ctx.now_s

    def _record(self, ctx: CycleContext) -> None:
        i = self._recorded
        if i >= self._t.shape[0]:
            return
        self._t[i] = ctx.now_s
        self._ee[i, 0] = float(self.ee_x_mm)
        self._ee[i, 1] = float(self.ee_y_mm)
        field = np.asarray(self.field_mT, dtype=np.float64).reshape(-1)
        valid = np.broadcast_to(np.asarray(self.valid, dtype=bool), field.shape)
        np.copyto(self._field[i], np.where(valid, field, np.nan))
        self._recorded = i + 1

    def _next(self, ctx: CycleContext) -> None:
        self._index += 1
        if self._index >= self._pattern.shape[0]:
            self._state = SequenceState.DONE
            self.done = True
            self.target_x_mm = float(self.ee_x_mm)
            self.target_y_mm = float(self.ee_y_mm)
            return
        self._command(ctx)

    def _fail(self, ctx: CycleContext, message: str) -> None:
        self._state = SequenceState.ERROR
        self.error = True
        self.fault(ctx, "calibration_move_timeout", message, Severity.WARNING)

    def _publish(self) -> None:
        k = max(int(self._pattern.shape[0]), 1)
        self.state = int(self._state)
        self.busy = self._state in (SequenceState.MOVING, SequenceState.SETTLING,
                                    SequenceState.AVERAGING)
        self.position = min(self._index + 1, k)
        done_positions = self._index + (self._taken / self._per_position
                                        if self._state is SequenceState.AVERAGING else 0.0)
        self.progress_pct = 100.0 * min(done_positions, k) / k
