"""Inverse and forward kinematics of the planar 4-cable robot (paper Eq. 12-16).

The EE translates without rotating (R = I), so cable i is the vector
l_i = A_i - S - D_i = C_i - S (Eq. 12, 14, 15) and its length is |C_i - S| (Eq. 13).

Forward kinematics (Eq. 16): subtracting the squared lengths of two cables i, j cancels
|S|^2 and leaves an equation linear in S,

    2 (C_j - C_i) . S = L_i^2 - L_j^2 - |C_i|^2 + |C_j|^2,

and two such pairs give a 2x2 linear system. The paper pairs cables (1, 2) and (3, 4)
and writes the matrix transposed; the transpose equals the inverse (up to a scale) only
for orthogonal, equal-length difference vectors, so we solve with the true inverse.
With our counter-clockwise corner order (0 = (-,-), 1 = (+,-), 2 = (+,+), 3 = (-,+)) the
paper's pairing would use two parallel edges (a singular system); the geometry picks
the best-conditioned pairing instead, the diagonals (0, 2) and (1, 3) for that order.
For lengths consistent with the geometry the closed form is exact for any anchors;
:func:`forward_kinematics` adds a Gauss-Newton least-squares refinement over all four
cables, which matters when the lengths are not consistent (encoder quantization,
cable stretch, drum errors).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from function_blocks.cdpr.geometry import CdprGeometry

FloatArray = npt.NDArray[np.float64]

_GN_MAX_ITERATIONS = 4
_GN_STEP_TOL_MM = 1e-9


def inverse_kinematics(geom: CdprGeometry, ee_xy_mm: npt.ArrayLike) -> FloatArray:
    """Cable lengths for an EE centre position (Eq. 13-14 with R = I).

    Parameters
    ----------
    geom
        Robot geometry.
    ee_xy_mm
        (2,) EE centre, or (N, 2) for N positions, mm.

    Returns
    -------
    numpy.ndarray
        (4,) or (N, 4) cable lengths, mm.

    Raises
    ------
    ValueError
        When the last axis of ``ee_xy_mm`` is not 2.
    """
    s = np.asarray(ee_xy_mm, dtype=np.float64)
    if s.shape[-1:] != (2,):
        raise ValueError(f"ee_xy_mm: expected shape (2,) or (N, 2), found {s.shape}")
    d = geom.cable_constants_mm - s[..., None, :]
    out: FloatArray = np.sqrt(np.einsum("...ij,...ij->...i", d, d))
    return out


def _check_lengths(lengths_mm: npt.ArrayLike) -> FloatArray:
    lengths = np.asarray(lengths_mm, dtype=np.float64)
    if lengths.shape[-1:] != (4,):
        raise ValueError(f"lengths_mm: expected shape (4,) or (N, 4), found {lengths.shape}")
    return lengths


def forward_kinematics_closed_form(geom: CdprGeometry, lengths_mm: npt.ArrayLike) -> FloatArray:
    """EE centre from cable lengths by the closed form of Eq. 16.

    Parameters
    ----------
    geom
        Robot geometry (supplies the cable pairing, see :attr:`CdprGeometry.fk_pairs`).
    lengths_mm
        (4,) or (N, 4) cable lengths, mm, in the geometry's corner order.

    Returns
    -------
    numpy.ndarray
        (2,) or (N, 2) EE centre, mm.
    """
    lengths = _check_lengths(lengths_mm)
    (p, q), (r, s) = geom.fk_pairs
    sq = lengths * lengths
    rhs = np.stack(
        [sq[..., p] - sq[..., q] + geom.fk_offsets[0],
         sq[..., r] - sq[..., s] + geom.fk_offsets[1]],
        axis=-1,
    )
    out: FloatArray = 0.5 * np.einsum("ij,...j->...i", geom.fk_matrix_inv, rhs)
    return out


def forward_kinematics(
    geom: CdprGeometry,
    lengths_mm: npt.ArrayLike,
    iterations: int = _GN_MAX_ITERATIONS,
) -> FloatArray:
    """EE centre from cable lengths: Eq. 16, then Gauss-Newton over all four cables.

    Minimizes sum_i (|C_i - S| - L_i)^2 starting from the closed form.

    Parameters
    ----------
    geom
        Robot geometry.
    lengths_mm
        (4,) or (N, 4) cable lengths, mm.
    iterations
        Maximum Gauss-Newton steps (stops earlier once a step is below 1e-9 mm).

    Returns
    -------
    numpy.ndarray
        (2,) or (N, 2) EE centre, mm (least-squares fit).
    """
    lengths = _check_lengths(lengths_mm)
    s = forward_kinematics_closed_form(geom, lengths)
    if lengths.ndim == 1:
        return _refine_one(geom, s, lengths, iterations)
    c = geom.cable_constants_mm
    for _ in range(iterations):
        d = s[..., None, :] - c  # (..., 4, 2), from C_i to S
        dist = np.sqrt(np.einsum("...ij,...ij->...i", d, d))
        dist = np.maximum(dist, 1e-12)
        jac = d / dist[..., None]  # d|S - C_i| / dS
        res = dist - lengths
        a = np.einsum("...i,...i->...", jac[..., 0], jac[..., 0])
        b = np.einsum("...i,...i->...", jac[..., 0], jac[..., 1])
        e = np.einsum("...i,...i->...", jac[..., 1], jac[..., 1])
        gx = np.einsum("...i,...i->...", jac[..., 0], res)
        gy = np.einsum("...i,...i->...", jac[..., 1], res)
        det = a * e - b * b
        det = np.where(np.abs(det) < 1e-12, 1e-12, det)
        step = np.stack([-(e * gx - b * gy) / det, -(a * gy - b * gx) / det], axis=-1)
        s = s + step
        if float(np.max(np.abs(step))) < _GN_STEP_TOL_MM:
            break
    return s


def _refine_one(
    geom: CdprGeometry, s: FloatArray, lengths: FloatArray, iterations: int
) -> FloatArray:
    # Scalar Gauss-Newton for one pose: numpy's per-call overhead dominates at 4 cables.
    cx = geom.cable_constants_mm[:, 0].tolist()
    cy = geom.cable_constants_mm[:, 1].tolist()
    ls = lengths.tolist()
    x = float(s[0])
    y = float(s[1])
    for _ in range(iterations):
        a = b = e = gx = gy = 0.0
        for i in range(4):
            dx = x - cx[i]
            dy = y - cy[i]
            dist = max(math.hypot(dx, dy), 1e-12)
            jx = dx / dist
            jy = dy / dist
            res = dist - ls[i]
            a += jx * jx
            b += jx * jy
            e += jy * jy
            gx += jx * res
            gy += jy * res
        det = a * e - b * b
        if abs(det) < 1e-12:
            break
        step_x = -(e * gx - b * gy) / det
        step_y = -(a * gy - b * gx) / det
        x += step_x
        y += step_y
        if max(abs(step_x), abs(step_y)) < _GN_STEP_TOL_MM:
            break
    s[0] = x
    s[1] = y
    return s


def in_workspace(geom: CdprGeometry, ee_xy_mm: npt.ArrayLike) -> bool:
    """Whether an EE centre is reachable: inside the C_i polygon shrunk by the margin,
    and every cable within its length limits.

    Parameters
    ----------
    geom
        Robot geometry.
    ee_xy_mm
        (2,) EE centre, mm.

    Raises
    ------
    ValueError
        When ``ee_xy_mm`` is not of shape (2,).
    """
    s = np.asarray(ee_xy_mm, dtype=np.float64)
    if s.shape != (2,):
        raise ValueError(f"ee_xy_mm: expected shape (2,), found {s.shape}")
    return geom.contains(s)
