"""A point-to-point path: dwell at each point, then a smooth (minimum-jerk) transfer."""

from __future__ import annotations

import numpy as np


class DwellPath:
    """Piecewise path through points: dwell, transfer, dwell, ...

    Transfers follow the quintic smoothstep ``10 u^3 - 15 u^4 + 6 u^5`` (zero velocity
    and acceleration at both ends), as a hand placing a magnet on a jig post would.

    Parameters
    ----------
    points_mm
        Shape (m, 3), mm.
    dwell_s
        Dwell at each point, shape (m,) or a scalar, s.
    transfer_s
        Transfer time to each next point, shape (m - 1,) or a scalar, s (> 0).
    """

    def __init__(self, points_mm: np.ndarray, dwell_s: np.ndarray | float,
                 transfer_s: np.ndarray | float) -> None:
        self.points_mm = np.asarray(points_mm, dtype=np.float64)
        m = self.points_mm.shape[0]
        dwell = np.broadcast_to(np.asarray(dwell_s, dtype=np.float64), (m,)).copy()
        transfer = np.broadcast_to(np.asarray(transfer_s, dtype=np.float64), (m - 1,)).copy()
        if np.any(dwell < 0) or np.any(transfer <= 0):
            raise ValueError("expected dwell_s >= 0 and transfer_s > 0")
        self.dwell_s = dwell
        self.transfer_s = transfer
        # Knots: dwell i spans [arrive[i], leave[i]]; transfer i spans [leave[i], arrive[i+1]].
        arrive = np.zeros(m)
        leave = np.zeros(m)
        t = 0.0
        for i in range(m):
            arrive[i] = t
            t += dwell[i]
            leave[i] = t
            if i < m - 1:
                t += transfer[i]
        self.arrive_s = arrive
        self.leave_s = leave

    @property
    def duration_s(self) -> float:
        """End of the last dwell, s."""
        return float(self.leave_s[-1])

    def positions_mm(self, t_s: np.ndarray) -> np.ndarray:
        """Positions at times ``t_s`` (n,), shape (n, 3), mm."""
        t = np.clip(np.atleast_1d(np.asarray(t_s, dtype=np.float64)), 0.0, self.duration_s)
        i = np.clip(np.searchsorted(self.arrive_s, t, side="right") - 1, 0, len(self.arrive_s) - 1)
        out = self.points_mm[i].copy()
        moving = (t > self.leave_s[i]) & (i < len(self.arrive_s) - 1)
        if np.any(moving):
            k = i[moving]
            u = (t[moving] - self.leave_s[k]) / self.transfer_s[k]
            s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
            step = self.points_mm[k + 1] - self.points_mm[k]
            out[moving] = self.points_mm[k] + s[:, None] * step
        return out

    def dwelling(self, t_s: np.ndarray, settle_s: float = 0.0) -> np.ndarray:
        """Whether each time is in a dwell, at least ``settle_s`` after arrival (n,)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        i = np.clip(np.searchsorted(self.arrive_s, t, side="right") - 1, 0, len(self.arrive_s) - 1)
        return np.asarray((t >= self.arrive_s[i] + settle_s) & (t <= self.leave_s[i]))
