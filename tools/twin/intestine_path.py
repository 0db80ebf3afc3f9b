"""A plausible 23-point small- and large-intestine path, smoothed, at constant speed.

Layout (global frame, mm, relative to the path centre; x right, y up), inside a
270 x 220 mm box as in the paper's phantom:

* small intestine, points 1-12: loops inside the abdomen, starting at the centre
  (so that the tracking robot, homed at the centre, starts under the capsule) and
  ending at the lower right, at the ileocecal junction;
* large intestine, points 13-23: an inverted U frame: cecum and ascending colon up the
  right side, hepatic flexure, transverse colon across the top, splenic flexure,
  descending colon down the left side, sigmoid and rectum at the lower left.

The points are joined by a centripetal Catmull-Rom spline (no cusps, no loops from
overshoot) and traversed at constant speed along the arc length.
"""

from __future__ import annotations

import numpy as np

INTESTINE_POINTS_MM = np.array([
    # small intestine
    [0.0, 0.0], [35.0, 15.0], [40.0, 50.0], [0.0, 65.0], [-45.0, 55.0], [-60.0, 15.0],
    [-40.0, -20.0], [0.0, -25.0], [45.0, -15.0], [65.0, -45.0], [25.0, -65.0],
    [65.0, -82.0],
    # large intestine: cecum, ascending, hepatic flexure, transverse, splenic flexure,
    # descending, sigmoid, rectum
    [105.0, -80.0], [112.0, -30.0], [112.0, 35.0], [98.0, 88.0], [35.0, 98.0],
    [-35.0, 98.0], [-98.0, 88.0], [-112.0, 35.0], [-112.0, -30.0], [-95.0, -80.0],
    [-45.0, -98.0],
])
"""(23, 2) control points, mm, relative to the path centre."""

PAPER_BOX_MM = (270.0, 220.0)
"""Size of the phantom the path must stay inside, x by y, mm."""

PAPER_MEAN_SPEED_MM_S = 18.53
"""Mean capsule speed of the paper's intestine experiment, mm/s."""


def catmull_rom(points: np.ndarray, samples_per_segment: int = 200,
                alpha: float = 0.5) -> np.ndarray:
    """Dense samples of a Catmull-Rom spline through every point.

    Parameters
    ----------
    points
        Control points, shape (m, d), m >= 2.
    samples_per_segment
        Samples per segment (the end point of the last segment is included).
    alpha
        0 uniform, 0.5 centripetal (default), 1 chordal.

    Returns
    -------
    np.ndarray
        Shape ((m - 1) * samples_per_segment + 1, d).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 2:
        raise ValueError(f"points: expected shape (m >= 2, d), found {p.shape}")
    # Mirror the ends so that the first and last segments have a tangent too.
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    out = []
    u = np.linspace(0.0, 1.0, samples_per_segment, endpoint=False)[:, None]
    for i in range(1, ext.shape[0] - 2):
        p0, p1, p2, p3 = ext[i - 1], ext[i], ext[i + 1], ext[i + 2]
        t0 = 0.0
        t1 = t0 + max(float(np.linalg.norm(p1 - p0)) ** alpha, 1e-9)
        t2 = t1 + max(float(np.linalg.norm(p2 - p1)) ** alpha, 1e-9)
        t3 = t2 + max(float(np.linalg.norm(p3 - p2)) ** alpha, 1e-9)
        t = t1 + u * (t2 - t1)
        # Barry-Goldman pyramid.
        a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
        a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
        a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
        b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
        b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
        out.append((t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2)
    out.append(p[-1][None, :])
    return np.vstack(out)


class ConstantSpeedPath:
    """A polyline (dense spline samples) traversed at constant speed.

    Parameters
    ----------
    samples_mm
        Dense path samples, shape (k, 2), mm.
    """

    def __init__(self, samples_mm: np.ndarray) -> None:
        self.samples_mm = np.asarray(samples_mm, dtype=np.float64)
        seg = np.linalg.norm(np.diff(self.samples_mm, axis=0), axis=1)
        self.arc_mm = np.concatenate([[0.0], np.cumsum(seg)])

    @property
    def length_mm(self) -> float:
        """Total arc length, mm."""
        return float(self.arc_mm[-1])

    def at_arc(self, s_mm: np.ndarray) -> np.ndarray:
        """Points at arc lengths ``s_mm`` (clamped to the path), shape (n, 2)."""
        s = np.clip(np.asarray(s_mm, dtype=np.float64), 0.0, self.length_mm)
        x = np.interp(s, self.arc_mm, self.samples_mm[:, 0])
        y = np.interp(s, self.arc_mm, self.samples_mm[:, 1])
        return np.stack([np.atleast_1d(x), np.atleast_1d(y)], axis=-1)
