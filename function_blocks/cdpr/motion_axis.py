"""CDPR motion axis: a planar EE target in mm to four CiA 402 CSP winch targets in counts.

Each cycle: forward kinematics of the drives' feedback (EE position), the state machine
(:class:`AxisState`), the velocity/acceleration-limited profile of the EE command,
inverse kinematics of the command and the conversion to counts. The drives are commanded
(``target_position`` from the profile) only in READY, MOVING and STOPPING, which need all
four drives operation enabled; in every other state ``target_position`` follows
``position_actual`` so that enabling never makes a drive jump.

On enabling, the axis holds the pose it finds (or the nearest reachable one) until the
target input changes. Leaving ERROR: drop ``enable`` while no drive reports a fault
(like MC_Reset). After a quick stop the axis holds while ``quick_stop`` is set, then
moves on to the current target.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from function_blocks.cdpr.axis_state import AxisState
from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import forward_kinematics, inverse_kinematics
from function_blocks.cdpr.profile import TrapezoidProfile
from function_blocks.cdpr.workspace import nearest_reachable
from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType
from runtime.process_image import Quality

FloatArray = npt.NDArray[np.float64]

_DEFAULT = CdprGeometry.square_frame()
_GEOMETRY_PARAMS = (
    "anchors_mm", "attachments_mm", "drum_radius_mm", "gear_ratio", "counts_per_turn",
    "winding_sign", "home_x_mm", "home_y_mm", "workspace_margin_mm",
    "min_cable_length_mm", "max_cable_length_mm",
)
_COMMANDING = (AxisState.READY, AxisState.MOVING, AxisState.STOPPING)
_DINT_MIN = -(2**31)
_DINT_MAX = 2**31 - 1


class CdprMotionAxis(FunctionBlock):
    """Planar 4-cable robot axis over four CiA 402 drives in cyclic synchronous position.

    Array ports of shape (4,) are in the corner order of the geometry (default
    counter-clockwise from bottom-left). Positions are counts relative to homing:
    counts 0 is the EE at ``home_x_mm, home_y_mm``; a rising edge of ``home`` takes the
    current counts as that pose.
    """

    position_actual = Input[Any](IecType.DINT, shape=(4,), unit="counts",
                                 doc="drive position actual values")
    operation_enabled = Input[Any](IecType.BOOL, shape=(4,), doc="drive in Operation enabled")
    drive_fault = Input[Any](IecType.BOOL, shape=(4,), doc="drive in Fault")
    target_x_mm = Input[float](IecType.LREAL, unit="mm", doc="EE target x")
    target_y_mm = Input[float](IecType.LREAL, unit="mm", doc="EE target y")
    enable = Input[bool](IecType.BOOL, doc="request the drives and follow the target")
    home = Input[bool](IecType.BOOL, doc="rising edge: the current pose is the home pose")
    quick_stop = Input[bool](IecType.BOOL, doc="decelerate at max accel and hold")

    drive_enable = Output[Any](IecType.BOOL, shape=(4,), doc="enable request per drive")
    target_position = Output[Any](IecType.DINT, shape=(4,), unit="counts",
                                  doc="CSP target per drive")
    ee_x_mm = Output[float](IecType.LREAL, unit="mm", doc="EE x from drive feedback (FK)")
    ee_y_mm = Output[float](IecType.LREAL, unit="mm", doc="EE y from drive feedback (FK)")
    cmd_x_mm = Output[float](IecType.LREAL, unit="mm", doc="profiled EE command x")
    cmd_y_mm = Output[float](IecType.LREAL, unit="mm", doc="profiled EE command y")
    cable_length_mm = Output[Any](IecType.LREAL, shape=(4,), unit="mm",
                                  doc="commanded (or, when not commanding, actual) lengths")
    state = Output[int](IecType.INT, default=int(AxisState.DISABLED), doc="AxisState value")
    following_error_mm = Output[float](IecType.LREAL, unit="mm",
                                       doc="max over cables of |commanded - actual| length")
    in_position = Output[bool](IecType.BOOL, doc="at rest on the target within the window")
    error = Output[bool](IecType.BOOL, doc="state is ERROR")
    target_clamped = Output[bool](IecType.BOOL, doc="the target was outside the workspace")

    anchors_mm = Param[Any](IecType.LREAL, shape=(4, 2), default=_DEFAULT.anchors_mm.tolist(),
                            unit="mm", doc="frame anchor points A_i")
    attachments_mm = Param[Any](IecType.LREAL, shape=(4, 2),
                                default=_DEFAULT.attachments_mm.tolist(), unit="mm",
                                doc="EE attachment points D_i relative to the EE centre")
    drum_radius_mm = Param[float](IecType.LREAL, default=_DEFAULT.drum_radius_mm,
                                  minimum=1e-3, unit="mm")
    gear_ratio = Param[float](IecType.LREAL, default=_DEFAULT.gear_ratio, minimum=1e-6,
                              doc="motor turns per drum turn")
    counts_per_turn = Param[float](IecType.LREAL, default=_DEFAULT.counts_per_turn,
                                   minimum=1.0, doc="encoder counts per motor turn")
    winding_sign = Param[float](IecType.LREAL, default=1.0, minimum=-1.0, maximum=1.0,
                                doc="+1: positive counts shorten the cable; -1 the reverse")
    home_x_mm = Param[float](IecType.LREAL, default=0.0, unit="mm")
    home_y_mm = Param[float](IecType.LREAL, default=0.0, unit="mm")
    workspace_margin_mm = Param[float](IecType.LREAL, default=_DEFAULT.workspace_margin_mm,
                                       minimum=0.0, unit="mm")
    min_cable_length_mm = Param[float](IecType.LREAL, default=_DEFAULT.min_cable_length_mm,
                                       minimum=0.0, unit="mm")
    max_cable_length_mm = Param[float](IecType.LREAL, default=_DEFAULT.max_cable_length_mm,
                                       minimum=0.0, unit="mm")
    max_speed_mm_s = Param[float](IecType.LREAL, default=100.0, minimum=1e-3, unit="mm/s")
    max_accel_mm_s2 = Param[float](IecType.LREAL, default=1000.0, minimum=1e-3,
                                   unit="mm/s^2")
    following_error_limit_mm = Param[float](IecType.LREAL, default=5.0, minimum=0.0,
                                            unit="mm")
    in_position_window_mm = Param[float](IecType.LREAL, default=0.5, minimum=0.0, unit="mm")
    enable_timeout_s = Param[float](IecType.LREAL, default=5.0, minimum=0.0, unit="s")
    feedback_delay_cycles = Param[int](IecType.INT, default=1, minimum=0, maximum=20,
                                       doc="cycles between a CSP target and its feedback")

    geometry: CdprGeometry

    def setup(self) -> None:
        self.geometry = self._build_geometry()
        self._profile = TrapezoidProfile(self.max_speed_mm_s, self.max_accel_mm_s2)
        self._state = AxisState.DISABLED
        self._offset_counts = np.zeros(4)
        self._counts = np.zeros(4)
        self._ee = self.geometry.home_xy_mm.copy()
        self._target = self.geometry.home_xy_mm.copy()
        self._raw_target = np.full(2, np.nan)
        self._clamp_warned = False
        self._nonfinite_warned = False
        self._home_prev = False
        self._enable_since_s = 0.0
        self._history = np.zeros((self.feedback_delay_cycles + 1, 4))
        self._history_index = 0
        self._cmd_lengths = self.geometry.home_lengths_mm.copy()
        self._lengths_actual = self.geometry.home_lengths_mm.copy()
        self._resync = False
        self._last_cycle: int | None = None

    def _build_geometry(self) -> CdprGeometry:
        return CdprGeometry(
            anchors_mm=np.array(self.anchors_mm, dtype=np.float64),
            attachments_mm=np.array(self.attachments_mm, dtype=np.float64),
            drum_radius_mm=self.drum_radius_mm,
            gear_ratio=self.gear_ratio,
            counts_per_turn=self.counts_per_turn,
            winding_sign=self.winding_sign,
            home_xy_mm=np.array([self.home_x_mm, self.home_y_mm]),
            workspace_margin_mm=self.workspace_margin_mm,
            min_cable_length_mm=self.min_cable_length_mm,
            max_cable_length_mm=self.max_cable_length_mm,
        )

    def on_param_changed(self, key: str) -> None:
        if key in _GEOMETRY_PARAMS:
            old = self.geometry
            try:
                self.geometry = self._build_geometry()
            except ValueError:
                self._restore_geometry_params(old)
                raise
            self._raw_target[:] = np.nan
            self._resync = True
        elif key in ("max_speed_mm_s", "max_accel_mm_s2"):
            self._profile.set_limits(self.max_speed_mm_s, self.max_accel_mm_s2)
        elif key == "feedback_delay_cycles":
            self._history = np.zeros((self.feedback_delay_cycles + 1, 4))
            self._history_index = 0
            self._resync = True

    def _restore_geometry_params(self, geom: CdprGeometry) -> None:
        self.__dict__.update(
            anchors_mm=geom.anchors_mm.copy(),
            attachments_mm=geom.attachments_mm.copy(),
            drum_radius_mm=geom.drum_radius_mm,
            gear_ratio=geom.gear_ratio,
            counts_per_turn=geom.counts_per_turn,
            winding_sign=float(np.asarray(geom.winding_sign).flat[0]),
            home_x_mm=float(geom.home_xy_mm[0]),
            home_y_mm=float(geom.home_xy_mm[1]),
            workspace_margin_mm=geom.workspace_margin_mm,
            min_cable_length_mm=geom.min_cable_length_mm,
            max_cable_length_mm=geom.max_cable_length_mm,
        )

    # -- cycle ---------------------------------------------------------------------------

    def call(self, ctx: CycleContext) -> None:
        geom = self.geometry
        if (self._last_cycle is not None and ctx.cycle > self._last_cycle + 1
                and self._state in (AxisState.ENABLING, *_COMMANDING)):
            # Not called for some cycles: the PLC left RUN (STOP or ERROR) and the
            # drivers' safe state disabled the drives. Enable again from the start
            # instead of taking the disabled drives for lost ones.
            self._state = AxisState.DISABLED
        self._last_cycle = ctx.cycle
        self._update_feedback()
        self._handle_home(ctx)
        self._update_target(ctx)

        faulted = bool(np.any(self.drive_fault))
        all_enabled = bool(np.all(self.operation_enabled))
        feedback_bad = self.input_quality("position_actual") is Quality.BAD
        state = self._state

        if state is AxisState.DISABLED:
            if self.enable:
                if faulted:
                    self._to_error(ctx, "drive_fault", "a drive is in Fault; cannot enable")
                else:
                    self._enable_since_s = ctx.now_s
                    self._state = AxisState.ENABLING
        elif state is AxisState.ENABLING:
            if not self.enable:
                self._state = AxisState.DISABLED
            elif faulted:
                self._to_error(ctx, "drive_fault", "a drive went to Fault while enabling")
            elif all_enabled and not feedback_bad:
                self._enter_commanding()
                self._hold_until_target_changes(ctx)
                self._state = AxisState.READY
            elif ctx.now_s - self._enable_since_s > self.enable_timeout_s:
                self._to_error(
                    ctx, "enable_timeout",
                    f"drives {np.flatnonzero(~np.asarray(self.operation_enabled)).tolist()} "
                    f"not operation enabled after {self.enable_timeout_s} s",
                )
        elif state in _COMMANDING:
            if faulted:
                self._to_error(ctx, "drive_fault", "a drive went to Fault")
            elif not all_enabled:
                self._to_error(
                    ctx, "drive_lost",
                    f"drives {np.flatnonzero(~np.asarray(self.operation_enabled)).tolist()} "
                    "left Operation enabled",
                )
            elif feedback_bad:
                self._to_error(ctx, "feedback_bad", "drive position feedback has BAD quality")
            else:
                if self._resync:
                    self._enter_commanding()
                self._run_profile(ctx)
        elif state is AxisState.ERROR and not self.enable and not faulted:
            self._state = AxisState.DISABLED

        self._write_outputs(geom)

    def _update_feedback(self) -> None:
        np.subtract(self.position_actual, self._offset_counts, out=self._counts)
        lengths = self.geometry.counts_to_lengths(self._counts)
        self._lengths_actual = lengths
        self._ee = forward_kinematics(self.geometry, lengths)

    def _handle_home(self, ctx: CycleContext) -> None:
        edge = bool(self.home) and not self._home_prev
        self._home_prev = bool(self.home)
        if not edge:
            return
        if self._state in (AxisState.MOVING, AxisState.STOPPING):
            self.fault(ctx, "home_refused", "home ignored while the axis moves",
                       Severity.WARNING)
            return
        self._offset_counts[:] = self.position_actual
        self._update_feedback()
        if self._state is AxisState.READY:
            self._enter_commanding()
            self._hold_until_target_changes(ctx)

    def _update_target(self, ctx: CycleContext) -> None:
        raw_x = float(self.target_x_mm)
        raw_y = float(self.target_y_mm)
        if not (math.isfinite(raw_x) and math.isfinite(raw_y)):
            if not self._nonfinite_warned:
                self.fault(ctx, "target_invalid",
                           f"target ({raw_x}, {raw_y}) mm is not finite; holding the last one",
                           Severity.WARNING)
                self._nonfinite_warned = True
            return
        self._nonfinite_warned = False
        if raw_x == self._raw_target[0] and raw_y == self._raw_target[1]:
            return
        self._raw_target[0] = raw_x
        self._raw_target[1] = raw_y
        if self.geometry.contains(self._raw_target):
            self._target[:] = self._raw_target
            self.target_clamped = False
            self._clamp_warned = False
            return
        fallback = self._profile.position_mm if self._state in _COMMANDING else self._ee
        self._target[:] = nearest_reachable(self.geometry, self._raw_target, fallback)
        self.target_clamped = True
        if not self._clamp_warned:
            self.fault(
                ctx, "target_unreachable",
                f"target ({raw_x:.3f}, {raw_y:.3f}) mm is outside the workspace; clamped to "
                f"({self._target[0]:.3f}, {self._target[1]:.3f}) mm",
                Severity.WARNING,
            )
            self._clamp_warned = True

    def _enter_commanding(self) -> None:
        self._profile.reset(self._ee)
        self._cmd_lengths = inverse_kinematics(self.geometry, self._ee)
        self._history[:] = self._cmd_lengths
        self._resync = False

    def _hold_until_target_changes(self, ctx: CycleContext) -> None:
        # Enabling must not move the robot: hold where it is until a new target arrives.
        self._target[:] = self._ee
        if not self.geometry.contains(self._target):
            self._target[:] = nearest_reachable(self.geometry, self._ee, self.geometry.home_xy_mm)
        self.target_clamped = False

    def _run_profile(self, ctx: CycleContext) -> None:
        stopping = self._state is AxisState.STOPPING or not self.enable or self.quick_stop
        if stopping:
            self._profile.stop_step(ctx.dt_s)
            if not self._profile.is_at_rest():
                self._state = AxisState.STOPPING
            elif not self.enable:
                self._state = AxisState.DISABLED
            elif self.quick_stop:
                self._state = AxisState.STOPPING
            else:
                self._state = AxisState.READY
        else:
            self._profile.step(self._target, ctx.dt_s)
            at_target = self._profile.is_at(self._target)
            self._state = AxisState.READY if at_target else AxisState.MOVING

        lengths = inverse_kinematics(self.geometry, self._profile.position_mm)
        self._cmd_lengths = lengths
        # Ring of delay + 1 commands: the slot after the one just written holds the
        # command sent feedback_delay_cycles ago, which the feedback latched now answers.
        n = len(self._history)
        self._history[self._history_index] = lengths
        delayed = self._history[(self._history_index + 1) % n]
        self._history_index = (self._history_index + 1) % n
        error_mm = float(np.max(np.abs(self._lengths_actual - delayed)))
        self.following_error_mm = error_mm
        if error_mm > self.following_error_limit_mm:
            self._to_error(
                ctx, "following_error",
                f"following error {error_mm:.3f} mm exceeds {self.following_error_limit_mm} mm",
            )

    def _to_error(self, ctx: CycleContext, code: str, message: str) -> None:
        self._state = AxisState.ERROR
        self.fault(ctx, code, message, Severity.ERROR)

    def _write_outputs(self, geom: CdprGeometry) -> None:
        state = self._state
        self.state = int(state)
        self.error = state is AxisState.ERROR
        self.ee_x_mm = float(self._ee[0])
        self.ee_y_mm = float(self._ee[1])
        if state in _COMMANDING:
            cmd = self._profile.position_mm
            lengths = self._cmd_lengths
            counts = geom.lengths_to_counts(lengths) + self._offset_counts
            np.clip(np.rint(counts), _DINT_MIN, _DINT_MAX, out=counts)
            self.target_position[:] = counts
            self.cable_length_mm[:] = lengths
            self.drive_enable[:] = True
            self.cmd_x_mm = float(cmd[0])
            self.cmd_y_mm = float(cmd[1])
            self.in_position = bool(
                state is AxisState.READY
                and self._profile.is_at(self._target)
                and math.hypot(self._ee[0] - cmd[0], self._ee[1] - cmd[1])
                <= self.in_position_window_mm
            )
        else:
            self.target_position[:] = self.position_actual
            self.cable_length_mm[:] = self._lengths_actual
            self.drive_enable[:] = state is AxisState.ENABLING
            self.cmd_x_mm = float(self._ee[0])
            self.cmd_y_mm = float(self._ee[1])
            self.in_position = False
            if state is not AxisState.ERROR:
                self.following_error_mm = 0.0
