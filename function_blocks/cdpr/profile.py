"""Online velocity- and acceleration-limited point-to-point profile in the plane.

Each cycle the profile moves its commanded position toward the (possibly changing)
target: the desired velocity points at the target with the largest speed from which it
can still stop exactly on the target at the acceleration limit, in whole cycles
(:func:`braking_speed`), capped by the speed limit; the change of velocity per cycle is
then limited to ``max_accel * dt`` (a vector limit, so the path toward a fixed target is
a straight line). For a fixed target this is the time-optimal trapezoid (triangle for
short moves) of the discrete-time system, which lands exactly, without overshoot.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

_LAND_TOL_MM = 1e-9


def braking_speed(distance_mm: float, max_accel_mm_s2: float, dt_s: float) -> float:
    """Largest speed from which a discrete-time axis can stop exactly after a distance.

    The axis moves ``v_k * dt`` per cycle and may lower ``v`` by at most ``a * dt`` per
    cycle. From speed ``x a dt`` (``x = k + f``, ``0 < f <= 1``) the shortest stop covers
    ``a dt^2 ((k + 1) f + k (k + 1) / 2)``; this inverts that relation.

    Parameters
    ----------
    distance_mm
        Remaining distance, mm (>= 0).
    max_accel_mm_s2
        Deceleration limit, mm/s^2 (> 0).
    dt_s
        Cycle time, s (> 0).

    Returns
    -------
    float
        Speed, mm/s.
    """
    unit = max_accel_mm_s2 * dt_s * dt_s
    big_d = distance_mm / unit
    k = math.floor((math.sqrt(1.0 + 8.0 * big_d) - 1.0) / 2.0)
    # Guard the floor against rounding at exact triangular numbers.
    while k > 0 and k * (k + 1) / 2.0 > big_d:
        k -= 1
    x = k + (big_d - k * (k + 1) / 2.0) / (k + 1)
    return x * max_accel_mm_s2 * dt_s


class TrapezoidProfile:
    """Commanded position and velocity of a 2-D point moving under speed/accel limits.

    Parameters
    ----------
    max_speed_mm_s
        Path speed limit, mm/s (> 0).
    max_accel_mm_s2
        Path acceleration limit, mm/s^2 (> 0), also used to stop.

    Attributes
    ----------
    position_mm
        (2,) commanded position, mm (updated in place).
    velocity_mm_s
        (2,) commanded velocity, mm/s: the last step divided by dt.
    """

    def __init__(self, max_speed_mm_s: float, max_accel_mm_s2: float) -> None:
        self.max_speed_mm_s = 0.0
        self.max_accel_mm_s2 = 0.0
        self.set_limits(max_speed_mm_s, max_accel_mm_s2)
        self.position_mm: FloatArray = np.zeros(2)
        self.velocity_mm_s: FloatArray = np.zeros(2)

    def set_limits(self, max_speed_mm_s: float, max_accel_mm_s2: float) -> None:
        """Change the limits (takes effect at the next step).

        Raises
        ------
        ValueError
            When a limit is not a positive finite number.
        """
        for name, value in (("max_speed_mm_s", max_speed_mm_s),
                            ("max_accel_mm_s2", max_accel_mm_s2)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: expected a positive number, found {value}")
        self.max_speed_mm_s = float(max_speed_mm_s)
        self.max_accel_mm_s2 = float(max_accel_mm_s2)

    def reset(self, position_mm: npt.ArrayLike) -> None:
        """Put the command at a position, at rest.

        Parameters
        ----------
        position_mm
            (2,) position, mm.
        """
        self.position_mm[:] = position_mm
        self.velocity_mm_s[:] = 0.0

    def is_at_rest(self) -> bool:
        """Whether the commanded velocity is zero."""
        return bool(self.velocity_mm_s[0] == 0.0 and self.velocity_mm_s[1] == 0.0)

    def is_at(self, target_mm: FloatArray) -> bool:
        """Whether the command sits exactly on ``target_mm`` (2,), at rest."""
        return bool(
            self.position_mm[0] == target_mm[0]
            and self.position_mm[1] == target_mm[1]
            and self.is_at_rest()
        )

    def step(self, target_mm: FloatArray, dt_s: float) -> FloatArray:
        """Advance one cycle toward a target.

        Parameters
        ----------
        target_mm
            (2,) target position, mm.
        dt_s
            Cycle time, s (> 0).

        Returns
        -------
        numpy.ndarray
            (2,) the new commanded position (the ``position_mm`` array itself).
        """
        ex = float(target_mm[0]) - float(self.position_mm[0])
        ey = float(target_mm[1]) - float(self.position_mm[1])
        dist = math.hypot(ex, ey)
        if dist == 0.0:
            return self._steer(0.0, 0.0, dt_s)
        speed = min(self.max_speed_mm_s, braking_speed(dist, self.max_accel_mm_s2, dt_s))
        self._steer(ex / dist * speed, ey / dist * speed, dt_s)
        # Land exactly when the step ended within rounding of the target, unless the
        # snap itself would make this cycle's step faster than the speed limit (a full
        # speed step that ends 1e-9 mm short); the next cycle then lands at rest.
        if (
            math.hypot(float(target_mm[0]) - self.position_mm[0],
                       float(target_mm[1]) - self.position_mm[1]) <= _LAND_TOL_MM
            and dist <= self.max_speed_mm_s * dt_s
        ):
            self.position_mm[:] = target_mm
        return self.position_mm

    def stop_step(self, dt_s: float) -> FloatArray:
        """Advance one cycle decelerating to rest at the acceleration limit.

        Returns
        -------
        numpy.ndarray
            (2,) the new commanded position (the ``position_mm`` array itself).
        """
        return self._steer(0.0, 0.0, dt_s)

    def _steer(self, vx_des: float, vy_des: float, dt_s: float) -> FloatArray:
        if not dt_s > 0.0:
            raise ValueError(f"dt_s: expected > 0, found {dt_s}")
        dvx = vx_des - float(self.velocity_mm_s[0])
        dvy = vy_des - float(self.velocity_mm_s[1])
        dv = math.hypot(dvx, dvy)
        dv_max = self.max_accel_mm_s2 * dt_s
        if dv > dv_max:
            dvx *= dv_max / dv
            dvy *= dv_max / dv
        self.velocity_mm_s[0] += dvx
        self.velocity_mm_s[1] += dvy
        if abs(self.velocity_mm_s[0]) < 1e-12 and abs(self.velocity_mm_s[1]) < 1e-12:
            self.velocity_mm_s[:] = 0.0
        self.position_mm[0] += self.velocity_mm_s[0] * dt_s
        self.position_mm[1] += self.velocity_mm_s[1] * dt_s
        return self.position_mm
