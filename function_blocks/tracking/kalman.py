"""A constant-velocity Kalman filter of the magnet's global position.

Each cycle's global estimate, FK(EE) + pose, is as noisy as the pose: a few tenths of
a millimetre at 40 mm above the array, millimetres at 80 mm, where a lateral shift and
a tilt of the magnet look alike to a 34 mm array. The estimator gives that uncertainty
(its covariance) with every pose, so a Kalman filter can weigh each sample by it:
close to the array it follows the samples almost at once, far away it averages many,
and a constant velocity passes without lag. The filter runs per axis on
``[position, velocity]`` with a white-acceleration process model.

The magnet's axis is filtered the same way, on the three components of the unit
vector (well defined at theta = 0, where phi is not), renormalized after each update.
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
    theta_deg = Input[float](IecType.LREAL, unit="deg", doc="axis polar angle from +z")
    phi_deg = Input[float](IecType.LREAL, unit="deg", doc="axis azimuth from +x")

    fx_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered global x")
    fy_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered global y")
    fz_mm = Output[float](IecType.LREAL, unit="mm", doc="filtered height")
    vx_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="filtered velocity x")
    vy_mm_s = Output[float](IecType.LREAL, unit="mm/s", doc="filtered velocity y")
    fsigma_xy_mm = Output[float](IecType.LREAL, unit="mm",
                                 doc="standard deviation of the filtered planar position")
    valid = Output[bool](IecType.BOOL, doc="the filter holds a track")
    ftheta_deg = Output[float](IecType.LREAL, unit="deg", doc="filtered polar angle")
    fphi_deg = Output[float](IecType.LREAL, unit="deg", doc="filtered azimuth")

    accel_noise_mm_s2 = Param[float](
        IecType.LREAL, default=300.0, minimum=1e-3, unit="mm/s^2",
        doc="white-acceleration density of the process model, sqrt(q): how briskly "
            "the capsule may change its velocity")
    extra_sigma_mm = Param[float](
        IecType.LREAL, default=0.2, minimum=0.0, unit="mm",
        doc="added to the pose's own sigma: what it does not know (FK error, gains)")
    axis_sigma_deg = Param[float](
        IecType.LREAL, default=1.0, minimum=1e-3, maximum=90.0, unit="deg",
        doc="noise of the estimated axis direction per sample")
    axis_accel_noise_deg_s2 = Param[float](
        IecType.LREAL, default=20.0, minimum=1e-3, unit="deg/s^2",
        doc="white angular-acceleration density of the axis model")
    gate_sigma = Param[float](
        IecType.LREAL, default=6.0, minimum=1.0,
        doc="an innovation beyond this many standard deviations restarts the track "
            "(the capsule jumped)")

    def setup(self) -> None:
        """Start without a track."""
        self._state: list[list[float]] | None = None  # per axis [p, v, P00, P01, P11]
        self._axis: list[list[float]] | None = None  # per unit-vector component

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
        noise = _process_noise(self.accel_noise_mm_s2 ** 2, dt)
        jumped = False
        for axis, (value, sigma) in zip(self._state, meas, strict=True):
            usable = self.ok and math.isfinite(value)
            score = _cv_step(axis, value if usable else None, self._r(sigma), dt, noise)
            jumped = jumped or score > self.gate_sigma ** 2
        if jumped:
            self.fault(ctx, "track_jump", "the magnet moved further than its model allows; "
                       "the filter restarts from the pose", Severity.INFO)
            self._state = None
            self._axis = None
            self.call(ctx)
            return
        self._filter_axis(dt)
        self._publish()

    def _filter_axis(self, dt: float) -> None:
        th, ph = math.radians(self.theta_deg), math.radians(self.phi_deg)
        measured = (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th))
        usable = self.ok and all(math.isfinite(c) for c in measured)
        r = math.radians(self.axis_sigma_deg) ** 2
        if self._axis is None:
            if usable:
                self._axis = [[c, 0.0, r, 0.0, 1e2] for c in measured]
            return
        noise = _process_noise(math.radians(self.axis_accel_noise_deg_s2) ** 2, dt)
        for comp, value in zip(self._axis, measured, strict=True):
            _cv_step(comp, value if usable else None, r, dt, noise)
        norm = math.sqrt(sum(c[0] * c[0] for c in self._axis))
        if norm > 0.0:
            for c in self._axis:
                c[0] /= norm

    def _r(self, sigma: float) -> float:
        s = sigma if math.isfinite(sigma) and sigma > 0.0 else 1.0
        return s * s + self.extra_sigma_mm ** 2

    def _publish(self) -> None:
        st = self._state
        self.valid = st is not None
        ax = self._axis
        if ax is None:
            self.ftheta_deg, self.fphi_deg = self.theta_deg, self.phi_deg
        else:
            mx, my, mz = ax[0][0], ax[1][0], ax[2][0]
            self.ftheta_deg = math.degrees(math.acos(max(-1.0, min(1.0, mz))))
            self.fphi_deg = math.degrees(math.atan2(my, mx)) if (mx or my) else 0.0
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


def _process_noise(q: float, dt: float) -> tuple[float, float, float]:
    """Covariance (P00, P01, P11) that white acceleration of density ``q`` adds in ``dt``."""
    return q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt


def _cv_step(state: list[float], value: float | None, r: float, dt: float,
             noise: tuple[float, float, float]) -> float:
    """Predict one constant-velocity state ``[p, v, P00, P01, P11]`` by ``dt`` and update
    it with ``value`` (variance ``r``) when given, in place.

    Returns
    -------
    float
        The squared innovation in units of its variance (0 without an update).
    """
    p, v, p00, p01, p11 = state
    p += v * dt
    p00 += dt * (2.0 * p01 + dt * p11) + noise[0]
    p01 += dt * p11 + noise[1]
    p11 += noise[2]
    score = 0.0
    if value is not None:
        s = p00 + r
        innovation = value - p
        score = innovation * innovation / s
        k0, k1 = p00 / s, p01 / s
        p += k0 * innovation
        v += k1 * innovation
        p00, p01, p11 = (1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01
    state[:] = [p, v, p00, p01, p11]
    return score
