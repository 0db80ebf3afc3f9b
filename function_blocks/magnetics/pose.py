"""Pose of an axisymmetric magnet: centre position and magnetization axis (5 DOF)."""

from __future__ import annotations

import math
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
    def _trusted(cls, position_mm: FloatArray, axis: FloatArray) -> Pose:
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

    def tangent_basis(self) -> FloatArray:
        """Two unit vectors spanning the plane normal to the axis, shape (2, 3).

        The returned array is cached; do not modify it.
        """
        return self._basis

    def moved(self, delta_mm: FloatArray, tangent_step: FloatArray) -> Pose:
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
        basis = self.tangent_basis()
        u1, u2 = float(tangent_step[0]), float(tangent_step[1])
        angle = math.hypot(u1, u2)
        if angle > 0.0:
            # Rodrigues about w = axis x direction: w is normal to the axis, so the
            # rotated axis stays in the plane of axis and direction.
            k = math.sin(angle) / angle
            axis = self.axis * math.cos(angle) + (k * u1) * basis[0] + (k * u2) * basis[1]
            axis /= math.sqrt(float(axis @ axis))
        else:
            axis = self.axis.copy()
        position = self.position_mm + np.asarray(delta_mm, dtype=np.float64)
        return Pose._trusted(position, axis)

    def angle_jacobian(self) -> FloatArray:
        """d(theta, phi)/d(tangent step), shape (2, 2), in rad/rad.

        The phi row is scaled by ``1/sin(theta)``, which grows without bound at the
        pole (phi is undefined there); ``sin(theta)`` is floored at 1e-12.
        """
        ax, ay, az = (float(v) for v in self.axis)
        sin_t = math.hypot(ax, ay)
        cos_p, sin_p = (ax / sin_t, ay / sin_t) if sin_t > 0.0 else (1.0, 0.0)
        e_theta = np.array([az * cos_p, az * sin_p, -sin_t])
        e_phi = np.array([-sin_p, cos_p, 0.0])
        basis = self.tangent_basis()
        out: FloatArray = np.array([basis @ e_theta, (basis @ e_phi) / max(sin_t, 1e-12)])
        return out

    def as_vector(self) -> FloatArray:
        """(x_mm, y_mm, z_mm, theta_deg, phi_deg), shape (5,)."""
        return np.array([*self.position_mm.tolist(), self.theta_deg, self.phi_deg])
