"""Pose of an axisymmetric magnet: centre position and magnetization axis (5 DOF)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.axis_frame import axis_frame

FloatArray = NDArray[np.float64]


def axis_from_angles(theta_deg: float, phi_deg: float) -> FloatArray:
    """Unit axis (sin t cos p, sin t sin p, cos t), shape (3,), from degrees (Eq. 4)."""
    t = math.radians(theta_deg)
    p = math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


@dataclass(frozen=True)
class Pose:
    """Magnet pose in the array frame.

    Attributes
    ----------
    position_mm
        Magnet centre (mm), shape (3,).
    axis
        Unit magnetization axis, shape (3,), north pole direction.
    """

    position_mm: FloatArray
    axis: FloatArray

    def __post_init__(self) -> None:
        pos = np.asarray(self.position_mm, dtype=np.float64).reshape(-1)
        ax = np.asarray(self.axis, dtype=np.float64).reshape(-1)
        if pos.shape != (3,):
            raise ValueError(f"expected position_mm of shape (3,), found {pos.shape}")
        if ax.shape != (3,):
            raise ValueError(f"expected axis of shape (3,), found {ax.shape}")
        norm = float(np.linalg.norm(ax))
        if not math.isfinite(norm) or norm < 1e-12:
            raise ValueError(f"expected a non-zero finite axis, found {ax.tolist()}")
        object.__setattr__(self, "position_mm", pos)
        object.__setattr__(self, "axis", ax / norm)

    @classmethod
    def from_angles(cls, position_mm: FloatArray | list[float],
                    theta_deg: float, phi_deg: float) -> Pose:
        """Pose from a position (mm, shape (3,)) and the angles of Eq. 4 (degrees)."""
        return cls(np.asarray(position_mm, dtype=np.float64), axis_from_angles(theta_deg, phi_deg))

    @property
    def theta_deg(self) -> float:
        """Polar angle of the axis from +z (degrees, 0..180)."""
        return math.degrees(math.acos(max(-1.0, min(1.0, float(self.axis[2])))))

    @property
    def phi_deg(self) -> float:
        """Azimuth of the axis from +x (degrees, -180..180; 0 on the z axis)."""
        return math.degrees(math.atan2(float(self.axis[1]), float(self.axis[0])))

    @classmethod
    def from_checked(cls, position_mm: FloatArray, axis: FloatArray) -> Pose:
        """Pose from already checked float64 arrays (solver hot path, no validation)."""
        pose = object.__new__(cls)
        object.__setattr__(pose, "position_mm", position_mm)
        object.__setattr__(pose, "axis", axis)
        return pose

    @cached_property
    def _basis(self) -> FloatArray:
        frame = axis_frame(self.axis)
        basis: FloatArray = frame[:, :2].T.copy()
        return basis

    @cached_property
    def _basis_list(self) -> list[list[float]]:
        return self._basis.tolist()  # type: ignore[no-any-return]

    def tangent_basis(self) -> FloatArray:
        """Two unit vectors spanning the plane normal to the axis, shape (2, 3).

        The returned array is cached; do not modify it.
        """
        return self._basis

    def moved(self, delta_mm: FloatArray | Sequence[float],
              tangent_step: FloatArray | Sequence[float]) -> Pose:
        """Pose after a solver step.

        Parameters
        ----------
        delta_mm
            Translation (mm), shape (3,).
        tangent_step
            Orientation step (rad), shape (2,), in the :meth:`tangent_basis` of this
            pose: the axis turns by ``|tangent_step|`` toward
            ``u1 * t1 + u2 * t2`` (a Rodrigues rotation about ``axis x direction``),
            which stays well defined at ``theta = 0``.

        Returns
        -------
        Pose
        """
        u1, u2 = float(tangent_step[0]), float(tangent_step[1])
        angle = math.hypot(u1, u2)
        # Three-component arithmetic on Python floats: cheaper than numpy calls on
        # (3,) arrays, and the solver moves a pose every iteration.
        if angle > 0.0:
            # Rodrigues about w = axis x direction: w is normal to the axis, so the
            # rotated axis stays in the plane of axis and direction.
            (t10, t11, t12), (t20, t21, t22) = self._basis_list
            a0, a1, a2 = self.axis.tolist()
            c = math.cos(angle)
            k = math.sin(angle) / angle
            k1, k2 = k * u1, k * u2
            b0 = a0 * c + k1 * t10 + k2 * t20
            b1 = a1 * c + k1 * t11 + k2 * t21
            b2 = a2 * c + k1 * t12 + k2 * t22
            inv_norm = 1.0 / math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
            axis = np.array([b0 * inv_norm, b1 * inv_norm, b2 * inv_norm])
        else:
            axis = self.axis.copy()
        d0, d1, d2 = (float(v) for v in delta_mm)
        p0, p1, p2 = self.position_mm.tolist()
        return Pose.from_checked(np.array([p0 + d0, p1 + d1, p2 + d2]), axis)

    def angle_jacobian(self) -> FloatArray:
        """d(theta, phi)/d(tangent step), shape (2, 2), in rad/rad.

        The phi row is scaled by ``1/sin(theta)``, which grows without bound at the
        pole (phi is undefined there); ``sin(theta)`` is floored at 1e-12.
        """
        ax, ay, az = self.axis.tolist()
        sin_t = math.hypot(ax, ay)
        cos_p, sin_p = (ax / sin_t, ay / sin_t) if sin_t > 0.0 else (1.0, 0.0)
        e_theta = (az * cos_p, az * sin_p, -sin_t)
        e_phi = (-sin_p, cos_p, 0.0)
        inv_sin = 1.0 / max(sin_t, 1e-12)
        rows = []
        for e, f in ((e_theta, 1.0), (e_phi, inv_sin)):
            rows.append([f * (t[0] * e[0] + t[1] * e[1] + t[2] * e[2])
                         for t in self._basis_list])
        out: FloatArray = np.array(rows)
        return out

    def as_vector(self) -> FloatArray:
        """(x_mm, y_mm, z_mm, theta_deg, phi_deg), shape (5,)."""
        return np.array([*self.position_mm.tolist(), self.theta_deg, self.phi_deg])
