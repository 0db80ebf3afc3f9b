"""The paper's experiments as deterministic magnet trajectories (README, "Simulation and
its error model").

Every position is in the GLOBAL frame, mm: x, y in the robot plane with the origin at
the frame centre, z up from the Hall-array plane. ``centre_xy_mm`` (default the origin,
normally the robot's home) places each scenario in the plane.

============  =========  ======================================================
scenario      EE         trajectory
============  =========  ======================================================
helical       fixed      z 50 -> 35 mm, 5 turns in 40 s, radius 0 -> 10 mm, axis +z
rotation      fixed      48 mm above the centre; theta = 30 + 10 sin(2 pi t / 16 s),
                         phi = 10 sin(2 pi t / 10 s) deg, 80 s
jig           tracking   4 s approach from above the centre to the first post; 8 columns
                         45 deg apart on a 60 mm circle, 8 heights 5..40 mm above the
                         40 mm plane (z = 45..80 mm), serpentine (up one column, down
                         the next); 2.0 s dwell per point (scored after 0.5 s settle),
                         1.0 s between heights, 2.0 s between columns; 202 s
intestine     tracking   23-point path (intestine_path.py) at 40 mm, constant speed
                         (18.53 mm/s by default), 1 s hold at the start and at the end
static        fixed      40 mm above the centre (``static_height_mm``), axis +z, 10 s
resting       fixed      at rest at a pose drawn from the seed: within 15 mm of the
                         centre, 35..50 mm high, theta 0..20 deg, any phi; 120 s
                         (the magnet of the self-calibration, ``plc calibrate``)
============  =========  ======================================================
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt

from tools.twin.dwell_path import DwellPath
from tools.twin.intestine_path import (
    INTESTINE_POINTS_MM,
    PAPER_MEAN_SPEED_MM_S,
    ConstantSpeedPath,
    catmull_rom,
)
from tools.twin.magnet_field import axis_from_angles


class Scenario(Enum):
    """Scenario names as used by ``plc run --scenario``."""

    HELICAL = "helical"
    ROTATION = "rotation"
    JIG = "jig"
    INTESTINE = "intestine"
    STATIC = "static"
    RESTING = "resting"


class EeMode(Enum):
    """Whether the end-effector stays at home or the tracking controller moves it."""

    FIXED = "fixed"
    TRACKING = "tracking"


class Scored(Enum):
    """A quantity a scenario scores (RMSE of the estimate against truth)."""

    X = "x"
    Y = "y"
    Z = "z"
    THETA = "theta"
    PHI = "phi"
    AXIS = "axis"


Trajectory = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""t (n,) s -> positions (n, 3) mm, theta (n,) deg, phi (n,) deg."""


@dataclass(frozen=True)
class MagnetPose:
    """True magnet pose at one instant (global frame).

    Attributes
    ----------
    t_s
        Time, s.
    position_mm
        Magnet centre, shape (3,), mm.
    theta_deg, phi_deg
        Axis angles (Eq. 4), deg.
    """

    t_s: float
    position_mm: np.ndarray
    theta_deg: float
    phi_deg: float

    def axis(self) -> np.ndarray:
        """Unit magnetization axis, shape (3,)."""
        return axis_from_angles(self.theta_deg, self.phi_deg)


@dataclass(frozen=True)
class ScenarioPlan:
    """One scenario, ready to sample.

    Attributes
    ----------
    scenario
        Which one.
    ee_mode
        EE fixed at home or tracking.
    duration_s
        Length of the run, s; the pose holds its final value afterwards.
    scored
        Quantities scored.
    description
        One line for reports.
    waypoints_mm
        Key points, shape (m, 3), mm (intestine: the 23 path points at 40 mm; jig: the 64
        posts in visiting order; others: empty).
    speed_mm_s
        Planar path speed (intestine), else 0.
    looped
        Plays on past its end: forward, then back along the same path, and so on (a
        continuous path, so the tracker follows it without a jump), every sample scored.
    """

    scenario: Scenario
    ee_mode: EeMode
    duration_s: float
    scored: tuple[Scored, ...]
    description: str
    trajectory: Trajectory = field(repr=False)
    scored_mask: Callable[[np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    waypoints_mm: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    speed_mm_s: float = 0.0
    looped: bool = False

    def path_time(self, t_s: npt.ArrayLike) -> np.ndarray:
        """Where on the path a run time falls, (n,) s in [0, duration]: clipped, or
        reflected at both ends when looped."""
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        if self.looped and self.duration_s > 0.0:
            period = 2.0 * self.duration_s
            phase = np.mod(np.maximum(t, 0.0), period)
            return np.asarray(self.duration_s - np.abs(phase - self.duration_s))
        return np.clip(t, 0.0, self.duration_s)

    def poses(self, t_s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorized pose: positions (n, 3) mm, theta (n,) deg, phi (n,) deg."""
        return self.trajectory(self.path_time(t_s))

    def pose_at(self, t_s: float) -> MagnetPose:
        """The pose at one time."""
        pos, theta, phi = self.poses(t_s)
        return MagnetPose(float(t_s), pos[0], float(theta[0]), float(phi[0]))

    def scored_at(self, t_s: npt.ArrayLike) -> np.ndarray:
        """Whether samples at ``t_s`` (n,) count in the score (jig: dwell after settling)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        inside = (t >= 0.0) & ((t <= self.duration_s) | self.looped)
        if self.scored_mask is None:
            return np.asarray(inside)
        return np.asarray(inside & self.scored_mask(self.path_time(t)))


def _const_angles(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros(n), np.zeros(n)


def _helical(centre: np.ndarray) -> ScenarioPlan:
    period_s = 40.0

    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        frac = t / period_s
        radius = 10.0 * frac
        angle = 2.0 * np.pi * 5.0 * frac
        pos = np.empty((t.size, 3))
        pos[:, 0] = centre[0] + radius * np.cos(angle)
        pos[:, 1] = centre[1] + radius * np.sin(angle)
        pos[:, 2] = 50.0 - 15.0 * frac
        return (pos, *_const_angles(t.size))

    return ScenarioPlan(Scenario.HELICAL, EeMode.FIXED, period_s, (Scored.X, Scored.Y, Scored.Z),
                        "magnet 50 -> 35 mm, 5-turn spiral to 10 mm radius, axis +z", traj)


def _rotation(centre: np.ndarray) -> ScenarioPlan:
    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = np.empty((t.size, 3))
        pos[:, 0:2] = centre
        pos[:, 2] = 48.0
        theta = 30.0 + 10.0 * np.sin(2.0 * np.pi * t / 16.0)
        phi = 10.0 * np.sin(2.0 * np.pi * t / 10.0)
        return pos, theta, phi

    return ScenarioPlan(Scenario.ROTATION, EeMode.FIXED, 80.0,
                        (Scored.THETA, Scored.PHI, Scored.AXIS),
                        "magnet at 48 mm; theta 30 +- 10 deg (16 s), phi 0 +- 10 deg (10 s)",
                        traj)


JIG_RADIUS_MM = 60.0
JIG_PLANE_MM = 40.0
JIG_HEIGHTS_MM = tuple(float(h) for h in range(5, 45, 5))
JIG_DWELL_S = 2.0
JIG_SETTLE_S = 0.5
JIG_HEIGHT_TRANSFER_S = 1.0
JIG_COLUMN_TRANSFER_S = 2.0
JIG_APPROACH_S = 4.0


def _jig(centre: np.ndarray) -> ScenarioPlan:
    posts = []
    transfers = []
    for col in range(8):
        a = np.radians(45.0 * col)
        xy = centre + JIG_RADIUS_MM * np.array([np.cos(a), np.sin(a)])
        heights = JIG_HEIGHTS_MM if col % 2 == 0 else JIG_HEIGHTS_MM[::-1]
        for j, h in enumerate(heights):
            posts.append([xy[0], xy[1], JIG_PLANE_MM + h])
            if posts[:-1]:
                transfers.append(JIG_COLUMN_TRANSFER_S if j == 0 else JIG_HEIGHT_TRANSFER_S)
    posts_mm = np.array(posts)
    start = np.array([[centre[0], centre[1], posts_mm[0, 2]]])
    points = np.vstack([start, posts_mm])
    dwell = np.concatenate([[0.0], np.full(len(posts), JIG_DWELL_S)])
    path = DwellPath(points, dwell, np.concatenate([[JIG_APPROACH_S], transfers]))

    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (path.positions_mm(t), *_const_angles(t.size))

    def mask(t: np.ndarray) -> np.ndarray:
        settled: np.ndarray = path.dwelling(t, JIG_SETTLE_S) & (t >= JIG_APPROACH_S)
        return settled

    return ScenarioPlan(Scenario.JIG, EeMode.TRACKING, path.duration_s,
                        (Scored.X, Scored.Y, Scored.Z),
                        "8 columns x 8 heights (45..80 mm), 2 s dwell per post", traj, mask,
                        posts_mm)


INTESTINE_HEIGHT_MM = 40.0
INTESTINE_HOLD_S = 1.0


def _intestine(centre: np.ndarray, speed_mm_s: float) -> ScenarioPlan:
    if not speed_mm_s > 0:
        raise ValueError(f"speed_mm_s: expected > 0, found {speed_mm_s}")
    points = INTESTINE_POINTS_MM + centre
    path = ConstantSpeedPath(catmull_rom(points))
    travel_s = path.length_mm / speed_mm_s

    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = np.empty((t.size, 3))
        pos[:, 0:2] = path.at_arc((t - INTESTINE_HOLD_S) * speed_mm_s)
        pos[:, 2] = INTESTINE_HEIGHT_MM
        return (pos, *_const_angles(t.size))

    way = np.column_stack([points, np.full(len(points), INTESTINE_HEIGHT_MM)])
    return ScenarioPlan(Scenario.INTESTINE, EeMode.TRACKING,
                        travel_s + 2.0 * INTESTINE_HOLD_S, (Scored.X, Scored.Y),
                        f"23-point intestine path at {speed_mm_s:.2f} mm/s, 40 mm height",
                        traj, waypoints_mm=way, speed_mm_s=speed_mm_s)


def _static(centre: np.ndarray, duration_s: float, height_mm: float) -> ScenarioPlan:
    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = np.empty((t.size, 3))
        pos[:, 0:2] = centre
        pos[:, 2] = height_mm
        return (pos, *_const_angles(t.size))

    return ScenarioPlan(Scenario.STATIC, EeMode.FIXED, duration_s,
                        (Scored.X, Scored.Y, Scored.Z),
                        f"magnet {height_mm:g} mm above home, axis +z", traj)


RESTING_DURATION_S = 120.0


def _resting(centre: np.ndarray, seed: int) -> ScenarioPlan:
    # Its own stream: the error model's draw from the same seed stays independent.
    rng = np.random.default_rng([seed, 0x7E57])
    xy = centre + rng.uniform(-15.0, 15.0, 2)
    z = float(rng.uniform(35.0, 50.0))
    theta, phi = float(rng.uniform(0.0, 20.0)), float(rng.uniform(-180.0, 180.0))

    def traj(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = np.empty((t.size, 3))
        pos[:, 0:2] = xy
        pos[:, 2] = z
        return pos, np.full(t.size, theta), np.full(t.size, phi)

    return ScenarioPlan(Scenario.RESTING, EeMode.FIXED, RESTING_DURATION_S,
                        (Scored.X, Scored.Y, Scored.Z),
                        f"magnet at rest at ({xy[0]:.1f}, {xy[1]:.1f}, {z:.1f}) mm, theta "
                        f"{theta:.1f}, phi {phi:.1f} deg", traj)


def build_scenario(
    scenario: Scenario | str,
    *,
    centre_xy_mm: npt.ArrayLike = (0.0, 0.0),
    speed_mm_s: float | None = None,
    speed_scale: float = 1.0,
    static_duration_s: float = 10.0,
    seed: int = 1,
    static_height_mm: float = 40.0,
    looped: bool = False,
) -> ScenarioPlan:
    """The plan of one scenario.

    Parameters
    ----------
    scenario
        A :class:`Scenario` or its name.
    centre_xy_mm
        Where the scenario sits in the global plane (normally the robot home), (2,) mm.
    speed_mm_s
        Intestine path speed; default ``18.53 * speed_scale``.
    speed_scale
        Multiplies the paper's intestine speed when ``speed_mm_s`` is not given.
    static_duration_s
        Length of the static scenario, s.
    seed
        Draws the magnet's pose of the resting scenario.
    static_height_mm
        Magnet height of the static scenario, mm.
    looped
        Play the path in a loop (:attr:`ScenarioPlan.looped`).

    Raises
    ------
    ValueError
        For an unknown name or a non-positive speed.
    """
    if isinstance(scenario, str):
        try:
            scenario = Scenario(scenario)
        except ValueError:
            names = ", ".join(s.value for s in Scenario)
            raise ValueError(f"scenario: expected one of {names}, found {scenario!r}") from None
    centre = np.asarray(centre_xy_mm, dtype=np.float64).reshape(2)
    plan = _plan(scenario, centre, speed_mm_s, speed_scale, static_duration_s, seed,
                 static_height_mm)
    return dataclasses.replace(plan, looped=True) if looped else plan


def _plan(scenario: Scenario, centre: np.ndarray, speed_mm_s: float | None,
          speed_scale: float, static_duration_s: float, seed: int,
          static_height_mm: float) -> ScenarioPlan:
    if scenario is Scenario.HELICAL:
        return _helical(centre)
    if scenario is Scenario.ROTATION:
        return _rotation(centre)
    if scenario is Scenario.JIG:
        return _jig(centre)
    if scenario is Scenario.INTESTINE:
        speed = PAPER_MEAN_SPEED_MM_S * speed_scale if speed_mm_s is None else speed_mm_s
        return _intestine(centre, float(speed))
    if scenario is Scenario.RESTING:
        return _resting(centre, int(seed))
    return _static(centre, static_duration_s, float(static_height_mm))
