"""A constant-velocity Kalman filter of the magnet's global position.

Each cycle's global estimate, FK(EE) + pose, is as noisy as the pose: a few tenths of
a millimetre at 40 mm above the array, millimetres at 80 mm, where a lateral shift and
a tilt of the magnet look alike to a 34 mm array. The estimator gives that uncertainty
(its covariance) with every pose, so a Kalman filter can weigh each sample by it:
close to the array it follows the samples almost at once, far away it averages many,
and a constant velocity passes without lag. The filter runs per axis on
``[position, velocity]`` with a white-acceleration process model.
"""

from __future__ import annotations

import math

from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class MagnetKalman(FunctionBlock):
    """Kalman-filtered global magnet position and velocity (per axis, CV model)."""

    x_mm = Input[float](IecType.LREAL, unit="mm", doc="global magnet x, FK(EE) + pose")
    y_mm = Input[float](IecType.LREAL, unit="mm", doc="global magnet y")
    z_mm = Input[float](IecType.LREAL, unit="mm", doc="magnet height above the array")
    sigma_x_mm = Input[float](IecType.LREAL, unit="mm", doc="pose standard deviation x")
    sigma_y_mm = Input[float](IecType.LREAL, unit="mm", doc="pose standard deviation y")
    sigma_z_mm = Input[float](IecType.LREAL, unit="mm", doc="pose standard deviation z")
    ok = Input[bool](IecType.BOOL, doc="this cycle's pose is valid")

    fx_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered global x")
    fy_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered global y")
    fz_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered height")
    vx_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="filtered velocity x")
    vy_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="filtered velocity y")
    fsigma_xy_mm = Output[float](IecType.LREAL, unit="mm",
                                 doc="standard deviation of the filtered planar position")
    valid = Output[bool](IecType.BOOL, doc="the filter holds a track")

    accel_noise_mm_s2 = Param[float](
        IecType.LREAL, default=300.0, minimum=1e-3, unit="mm/s^2",
        doc="white-acceleration density of the process model, sqrt(q): how briskly "
            "the capsule may change its velocity")
    extra_sigma_mm = Param[float](
        IecType.LREAL, default=0.2, minimum=0.0, unit="mm",
        doc="added to the pose's own sigma: what it does not know (FK error, gains)")
    gate_sigma = Param[float](
        IecType.LREAL, default=6.0, minimum=1.0,
        doc="an innovation beyond this many standard deviations restarts the track "
            "(the capsule jumped)")

    def setup(self) -> None:
        """Start without a track."""
        self._state: list[list[float]] | None = None  # per axis [p, v, P00, P01, P11]

    def call(self, ctx: CycleContext) -> None:
        """Predict by one cycle, then update with this cycle's pose when it is valid."""
        dt = ctx.dt_s
        meas = ((self.x_mm, self.sigma_x_mm), (self.y_mm, self.sigma_y_mm),
                (self.z_mm, self.sigma_z_mm))
        if self._state is None:
            if self.ok and all(math.isfinite(v) for v, _ in meas):
                self._state = [[v, 0.0, self._r(s), 0.0, 1e6] for v, s in meas]
            self._publish()
            return
        q = self.accel_noise_mm_s2 ** 2
        q11, q12, q22 = q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt
        jumped = False
        for axis, (value, sigma) in zip(self._state, meas, strict=True):
            p, v, p00, p01, p11 = axis
            p += v * dt
            p00 += dt * (2.0 * p01 + dt * p11) + q11
            p01 += dt * p11 + q12
            p11 += q22
            if self.ok and math.isfinite(value):
                r = self._r(sigma)
                s = p00 + r
                innovation = value - p
                if innovation * innovation > self.gate_sigma ** 2 * s:
                    jumped = True
                k0, k1 = p00 / s, p01 / s
                p += k0 * innovation
                v += k1 * innovation
                p00, p01, p11 = (1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01
            axis[:] = [p, v, p00, p01, p11]
        if jumped:
            self.fault(ctx, "track_jump", "the magnet moved further than its model allows; "
                       "the filter restarts from the pose", Severity.INFO)
            self._state = None
            self.call(ctx)
            return
        self._publish()

    def _r(self, sigma: float) -> float:
        s = sigma if math.isfinite(sigma) and sigma > 0.0 else 1.0
        return s * s + self.extra_sigma_mm ** 2

    def _publish(self) -> None:
        st = self._state
        self.valid = st is not None
        if st is None:
            self.fx_mm, self.fy_mm, self.fz_mm = self.x_mm, self.y_mm, self.z_mm
            self.vx_mm_s = self.vy_mm_s = 0.0
            self.fsigma_xy_mm = math.inf
            return
        self.fx_mm, self.fy_mm, self.fz_mm = st[0][0], st[1][0], st[2][0]
        self.vx_mm_s, self.vy_mm_s = st[0][1], st[1][1]
        self.fsigma_xy_mm = math.sqrt(st[0][2] + st[1][2])

    def on_param_changed(self, key: str) -> None:
        """New tuning applies from the next cycle; the track is kept."""
