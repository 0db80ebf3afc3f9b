"""Tracking controller: keep the Hall array under the magnet, with a noise deadband.

Global magnet position (mm, robot frame, z from the array plane):

    magnet = EE(t_sample) + mount + offset

where ``offset`` is the estimator's pose in the array frame, ``mount`` the array centre
relative to the EE centre, and ``EE(t_sample)`` the FK feedback of the same instant as
the field sample: the field may be ``sensor_latency_cycles`` older than the drive
feedback, so the EE positions pass a delay line of that length before pairing.

Deadband with hysteresis: idle while the planar offset stays within ``deadband_mm``;
once it exceeds it, re-target every cycle so that the array goes under the magnet
(optionally ahead of it by ``lead_time_s`` of its estimated velocity), and stop
re-targeting only once the offset is below ``deadband_mm - hysteresis_mm`` and the
magnet has slowed below ``settle_speed_mm_s``; the target then holds. While the
estimate is not ok the target holds and tracking pauses. While disabled the target
follows the EE feedback, so that enabling (of this block or of the axis) never moves
the robot by itself.
"""

from __future__ import annotations

import math

import numpy as np

from function_blocks.tracking.delay_line import DelayLine
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class TrackingController(FunctionBlock):
    """Planar magnet tracking for the CDPR (paper section 2.2, Eq. 17-18)."""

    offset_x_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet x in the array frame")
    offset_y_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet y in the array frame")
    offset_z_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet z in the array frame")
    estimate_ok = Input[bool](IecType.BOOL, doc="the estimator's pose is valid")
    ee_x_mm = Input[float](IecType.LREAL, unit="mm", doc="EE x from FK of the feedback")
    ee_y_mm = Input[float](IecType.LREAL, unit="mm", doc="EE y from FK of the feedback")
    enable = Input[bool](IecType.BOOL, doc="track the magnet")
    filtered_x_mm = Input[float](IecType.LREAL, unit="mm",
                                 doc="optional: filtered global magnet x (last cycle)")
    filtered_y_mm = Input[float](IecType.LREAL, unit="mm", doc="optional: filtered y")
    filtered_vx_mm_s = Input[float](IecType.LREAL, unit="mm/s", doc="optional: its vx")
    filtered_vy_mm_s = Input[float](IecType.LREAL, unit="mm/s", doc="optional: its vy")
    filtered_valid = Input[bool](
        IecType.BOOL, doc="steer by the filtered position (MagnetKalman) instead of the "
                          "raw one: far from the array the raw pose's noise would make "
                          "the robot chase it")

    target_x_mm = Output[float](IecType.LREAL, unit="mm", doc="EE target x for the axis")
    target_y_mm = Output[float](IecType.LREAL, unit="mm", doc="EE target y for the axis")
    magnet_x_mm = Output[float](IecType.LREAL, unit="mm", doc="global magnet x")
    magnet_y_mm = Output[float](IecType.LREAL, unit="mm", doc="global magnet y")
    magnet_z_mm = Output[float](IecType.LREAL, unit="mm", doc="magnet z above the EE plane")
    magnet_vx_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="estimated magnet vx")
    magnet_vy_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="estimated magnet vy")
    tracking = Output[bool](IecType.BOOL, doc="re-targeting (beyond the deadband)")
    offset_mm = Output[float](IecType.LREAL, unit="mm", doc="planar norm of the offset")

    deadband_mm = Param[float](IecType.LREAL, default=3.0, minimum=0.0, unit="mm",
                               doc="start tracking beyond this planar offset")
    hysteresis_mm = Param[float](IecType.LREAL, default=1.5, minimum=0.0, unit="mm",
                                 doc="stop tracking below deadband - hysteresis")
    settle_speed_mm_s = Param[float](IecType.LREAL, default=5.0, minimum=0.0, unit="mm/s",
                                     doc="stop tracking only when the magnet is this slow")
    max_speed_mm_s = Param[float](IecType.LREAL, default=200.0, minimum=0.0, unit="mm/s",
                                  doc="cap on the velocity used for the lead")
    lead_time_s = Param[float](IecType.LREAL, default=0.03, minimum=0.0, maximum=1.0,
                               unit="s", doc="target ahead of the magnet by v * lead (0: off)")
    velocity_filter_s = Param[float](IecType.LREAL, default=0.05, minimum=0.0, unit="s",
                                     doc="time constant of the velocity low-pass")
    sensor_latency_cycles = Param[int](IecType.INT, default=0, minimum=0, maximum=50,
                                       doc="cycles the field sample is older than feedback")
    mount_x_mm = Param[float](IecType.LREAL, default=0.0, unit="mm",
                              doc="array centre relative to the EE centre, x")
    mount_y_mm = Param[float](IecType.LREAL, default=0.0, unit="mm",
                              doc="array centre relative to the EE centre, y")
    mount_z_mm = Param[float](IecType.LREAL, default=0.0, unit="mm",
                              doc="array plane relative to the EE plane, z")

    def setup(self) -> None:
        self._ee_line = DelayLine(self.sensor_latency_cycles, 2)
        self._ee_now = np.zeros(2)
        self._magnet = np.zeros(3)
        self._prev_magnet = np.zeros(2)
        self._velocity = np.zeros(2)
        self._have_prev = False
        self._tracking = False
        self._primed = False

    def on_param_changed(self, key: str) -> None:
        if key == "sensor_latency_cycles":
            self._ee_line = DelayLine(self.sensor_latency_cycles, 2)

    def call(self, ctx: CycleContext) -> None:
        self._ee_now[0] = self.ee_x_mm
        self._ee_now[1] = self.ee_y_mm
        ee_paired = self._ee_line.push(self._ee_now)
        if not self._primed:
            self.target_x_mm = float(self._ee_now[0])
            self.target_y_mm = float(self._ee_now[1])
            self._primed = True

        ox = float(self.offset_x_mm)
        oy = float(self.offset_y_mm)
        oz = float(self.offset_z_mm)
        ok = bool(self.estimate_ok) and math.isfinite(ox + oy + oz)
        if ok:
            self.offset_mm = math.hypot(ox, oy)
            self._magnet[0] = ee_paired[0] + self.mount_x_mm + ox
            self._magnet[1] = ee_paired[1] + self.mount_y_mm + oy
            self._magnet[2] = self.mount_z_mm + oz
            self._update_velocity(ctx.dt_s)
            self.magnet_x_mm = float(self._magnet[0])
            self.magnet_y_mm = float(self._magnet[1])
            self.magnet_z_mm = float(self._magnet[2])
        else:
            self._have_prev = False
            self._velocity[:] = 0.0
        self.magnet_vx_mm_s = float(self._velocity[0])
        self.magnet_vy_mm_s = float(self._velocity[1])

        if not self.enable:
            self._tracking = False
            self.target_x_mm = float(self._ee_now[0])
            self.target_y_mm = float(self._ee_now[1])
        elif not ok:
            self._tracking = False
        else:
            if self.filtered_valid:
                # The filter's output is one cycle old: bring it to this cycle.
                dt = ctx.dt_s
                mx = float(self.filtered_x_mm) + dt * float(self.filtered_vx_mm_s)
                my = float(self.filtered_y_mm) + dt * float(self.filtered_vy_mm_s)
                vx, vy = float(self.filtered_vx_mm_s), float(self.filtered_vy_mm_s)
                self.offset_mm = math.hypot(mx - self.mount_x_mm - float(self._ee_now[0]),
                                            my - self.mount_y_mm - float(self._ee_now[1]))
            else:
                mx, my = float(self._magnet[0]), float(self._magnet[1])
                vx, vy = float(self._velocity[0]), float(self._velocity[1])
            self._decide(math.hypot(vx, vy))
            if self._tracking:
                lead = self.lead_time_s
                self.target_x_mm = mx - self.mount_x_mm + lead * vx
                self.target_y_mm = my - self.mount_y_mm + lead * vy
        self.tracking = self._tracking

    def _update_velocity(self, dt_s: float) -> None:
        if not self._have_prev:
            self._prev_magnet[:] = self._magnet[:2]
            self._velocity[:] = 0.0
            self._have_prev = True
            return
        raw = (self._magnet[:2] - self._prev_magnet) / dt_s
        self._prev_magnet[:] = self._magnet[:2]
        # First-order low-pass, exact discretization of the time constant.
        tau = self.velocity_filter_s
        alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt_s / tau)
        self._velocity += alpha * (raw - self._velocity)
        speed = math.hypot(float(self._velocity[0]), float(self._velocity[1]))
        if speed > self.max_speed_mm_s:
            self._velocity *= self.max_speed_mm_s / speed

    def _decide(self, speed: float) -> None:
        offset = float(self.offset_mm)
        if not self._tracking:
            self._tracking = offset > self.deadband_mm
            return
        settle_mm = max(self.deadband_mm - self.hysteresis_mm, 0.0)
        if offset < settle_mm and speed < self.settle_speed_mm_s:
            self._tracking = False
