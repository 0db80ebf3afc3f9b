"""Nearest reachable EE position for a target outside the workspace."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from function_blocks.cdpr.geometry import CdprGeometry

FloatArray = npt.NDArray[np.float64]

_PROJECTION_ROUNDS = 20
_BISECTION_STEPS = 40


def project_onto_polygon(vertices_mm: FloatArray, point_mm: FloatArray) -> FloatArray:
    """Nearest point of a closed convex polygon to a point (the point itself if inside).

    Parameters
    ----------
    vertices_mm
        (M, 2) polygon vertices, counter-clockwise.
    point_mm
        (2,) point.

    Returns
    -------
    numpy.ndarray
        (2,) nearest point.
    """
    a = vertices_mm
    b = np.roll(vertices_mm, -1, axis=0)
    edge = b - a
    # Left of every counter-clockwise edge means inside.
    cross = edge[:, 0] * (point_mm[1] - a[:, 1]) - edge[:, 1] * (point_mm[0] - a[:, 0])
    if np.all(cross >= 0.0):
        return np.array(point_mm, dtype=np.float64)
    t = np.einsum("ij,ij->i", point_mm - a, edge) / np.einsum("ij,ij->i", edge, edge)
    t = np.clip(t, 0.0, 1.0)
    candidates = a + t[:, None] * edge
    dist = np.linalg.norm(candidates - point_mm, axis=1)
    return np.array(candidates[int(np.argmin(dist))])


def nearest_reachable(
    geom: CdprGeometry, target_xy_mm: FloatArray, fallback_xy_mm: FloatArray
) -> FloatArray:
    """A reachable EE position close to a target (the target itself when reachable).

    Projects onto the margin polygon (exact), then alternates projections onto the
    violated cable-length circles and the polygon; when that does not converge, bisects
    on the segment from ``fallback_xy_mm`` (a reachable point, e.g. the current command)
    toward the candidate.

    Parameters
    ----------
    geom
        Robot geometry.
    target_xy_mm
        (2,) requested EE centre, mm (finite).
    fallback_xy_mm
        (2,) a reachable EE centre, mm.

    Returns
    -------
    numpy.ndarray
        (2,) reachable EE centre, mm.
    """
    target = np.asarray(target_xy_mm, dtype=np.float64)
    if geom.contains(target):
        return target.copy()
    c = geom.cable_constants_mm
    lo = geom.min_cable_length_mm
    hi = geom.max_cable_length_mm
    point = project_onto_polygon(geom.workspace_vertices_mm, target)
    for _ in range(_PROJECTION_ROUNDS):
        if geom.contains(point):
            return point
        d = point - c
        dist = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
        for i in range(4):
            if dist[i] > hi:
                point = c[i] + d[i] * (hi / dist[i])
                break
            if dist[i] < lo:
                point = c[i] + d[i] * (lo / dist[i])
                break
        point = project_onto_polygon(geom.workspace_vertices_mm, point)
    fallback = np.asarray(fallback_xy_mm, dtype=np.float64)
    if not geom.contains(fallback):
        fallback = geom.home_xy_mm
    lo_t, hi_t = 0.0, 1.0
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo_t + hi_t)
        if geom.contains(fallback + mid * (point - fallback)):
            lo_t = mid
        else:
            hi_t = mid
    return np.array(fallback + lo_t * (point - fallback))
