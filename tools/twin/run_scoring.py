"""Scoring and plotting of a simulated run: accuracy beside the paper, the bound, Figure 14.

The simulated machine records truth and estimates each cycle (:class:`RunRecord`); these
functions turn a record into the report's ``localization``, ``tracking`` and
``sensing_area`` figures and into the ``--plot`` picture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

PAPER = {
    "helical": {"localization": {"rmse_mm": {"x": 0.9531, "y": 0.8495, "z": 1.1382}}},
    "rotation": {"localization": {"rmse_deg": {"theta": 1.1449, "phi": 1.0408}}},
    "jig": {"tracking": {"rmse_mm": {"x": 2.92, "y": 1.72, "z": 1.16}}},
    "intestine": {"tracking": {"rmse_mm": {"x": 2.24, "y": 2.60}}},
    "static": {},
    "resting": {},
}
"""Table 1 and section 3.3 of Kim et al. 2020."""

PHI_MIN_THETA_DEG = 5.0
"""phi is scored only on samples whose true theta is at least this (deg)."""

@dataclass
class RunRecord:
    """Per-cycle samples for the report (plain lists: cheap appends on the cycle)."""

    t: list[float] = field(default_factory=list)
    scored: list[bool] = field(default_factory=list)
    true_array: list[tuple[float, float, float]] = field(default_factory=list)
    true_angles: list[tuple[float, float]] = field(default_factory=list)
    true_global: list[tuple[float, float, float]] = field(default_factory=list)
    true_ee: list[tuple[float, float]] = field(default_factory=list)
    est_array: list[tuple[float, float, float]] = field(default_factory=list)
    est_angles: list[tuple[float, float]] = field(default_factory=list)
    est_ok: list[bool] = field(default_factory=list)
    est_global: list[tuple[float, float, float]] = field(default_factory=list)
    ee: list[tuple[float, float]] = field(default_factory=list)


def score_run(r: RunRecord, scenario: str, estimator: Any, noise_mT: float,
              geometry: Any) -> dict[str, Any]:
    """Accuracy figures of a run beside the paper's values.

    Parameters
    ----------
    r
        The per-cycle truth and estimates.
    scenario
        Scenario name (selects the paper's values).
    estimator
        The PLC's estimator block (its model and array give the Cramer-Rao bound).
    noise_mT
        Hall noise of the error model (mT rms).
    geometry
        The cable robot's geometry (the sensing area).
    """
    out: dict[str, Any] = {"scenario": scenario, "paper": PAPER.get(scenario, {})}
    if not r.t:
        return out
    mask = np.array(r.scored)
    n = int(mask.sum())
    ok = np.array(r.est_ok)
    ta, ea = np.array(r.true_array), np.array(r.est_array)
    tang, eang = np.array(r.true_angles), np.array(r.est_angles)
    tg, eg = np.array(r.true_global), np.array(r.est_global)
    ee, tee = np.array(r.ee), np.array(r.true_ee)
    loc: dict[str, Any] = {"samples": n, "lost_or_unconverged": int((~ok & mask).sum())}
    if n:
        d = ea[mask] - ta[mask]
        loc["rmse_mm"] = {k: _rms(d[:, i]) for i, k in enumerate("xyz")}
        dth = eang[mask, 0] - tang[mask, 0]
        # phi is undefined on the axis: score it only where the axis is tilted.
        tilted = tang[mask, 0] >= PHI_MIN_THETA_DEG
        dph = _wrap_deg(eang[mask, 1] - tang[mask, 1])[tilted]
        loc["rmse_deg"] = {"theta": _rms(dth), "phi": _rms(dph) if len(dph) else None}
        loc["axis_rmse_deg"] = _rms(_axis_angle_deg(tang[mask], eang[mask]))
        loc["cramer_rao_mm_deg"] = _crb(estimator, noise_mT, ta[mask], tang[mask])
        crb = loc["cramer_rao_mm_deg"]
        rmse = {**loc["rmse_mm"], **loc["rmse_deg"]}
        loc["efficiency"] = {k: rmse[k] / crb[k] for k in ("x", "y", "z", "theta", "phi")
                             if crb.get(k) and rmse.get(k) is not None}
    out["localization"] = loc
    trk: dict[str, Any] = {"samples": n}
    if n:
        dg = eg[mask] - tg[mask]
        trk["rmse_mm"] = {"x": _rms(dg[:, 0]), "y": _rms(dg[:, 1]), "z": _rms(dg[:, 2])}
        trk["max_error_mm"] = float(np.max(np.hypot(dg[:, 0], dg[:, 1])))
        trk["ee_fk_error_rmse_mm"] = {"x": _rms(ee[mask, 0] - tee[mask, 0]),
                                      "y": _rms(ee[mask, 1] - tee[mask, 1])}
    trk["ee_range_mm"] = {"x": [float(ee[:, 0].min()), float(ee[:, 0].max())],
                          "y": [float(ee[:, 1].min()), float(ee[:, 1].max())]}
    offset = np.hypot(tg[:, 0] - tee[:, 0], tg[:, 1] - tee[:, 1])
    trk["array_offset_rms_mm"] = _rms(offset)
    trk["array_offset_max_mm"] = float(offset[mask].max()) if n else None
    out["tracking"] = trk
    out["sensing_area"] = _sensing_area(geometry)
    return out

def _crb(est: Any, noise_mT: float, true_array: np.ndarray,
         true_angles: np.ndarray) -> dict[str, float | None]:
    """RMS over the run of the Cramer-Rao bound at the true poses (every 10th)."""
    from function_blocks.magnetics.cramer_rao import cramer_rao_bound
    from function_blocks.magnetics.pose import Pose

    # The bound of the very model and array the PLC's estimator fits.
    estimator = est.estimator()
    model, array = estimator.model, estimator.array
    noise = float(noise_mT) or 1e-3
    step = max(1, len(true_array) // 200)
    bounds = [cramer_rao_bound(model, array, Pose.from_angles(list(pos), th, ph), noise)
              for pos, (th, ph) in zip(true_array[::step], true_angles[::step], strict=True)]
    sq = np.square(bounds)
    b = np.sqrt(np.mean(sq, axis=0))
    out: dict[str, float | None] = {
        k: float(b[i]) for i, k in enumerate(("x", "y", "z", "theta", "phi"))}
    tilted = true_angles[::step, 0] >= PHI_MIN_THETA_DEG
    out["phi"] = float(np.sqrt(np.mean(sq[tilted, 4]))) if tilted.any() else None
    return out

def _sensing_area(geom: Any) -> dict[str, Any]:
    """The area the robot can put the array under: its workspace polygon's box."""
    xs = np.linspace(-500, 500, 201)
    grid = np.stack(np.meshgrid(xs, xs, indexing="ij"), axis=-1).reshape(-1, 2)
    inside = grid[geom.contains_points(grid)]
    arr = inside if len(inside) else np.zeros((1, 2))
    return {"x_mm": [float(arr[:, 0].min()), float(arr[:, 0].max())],
            "y_mm": [float(arr[:, 1].min()), float(arr[:, 1].max())],
            "paper_mm": [-70.0, 70.0]}


def plot_run(r: RunRecord, plan: Any, scenario: str, report: dict[str, Any],
             path: str) -> None:
    """Draw the paper's Figure 14: true path, estimate and EE path, seen from above,
    and the error and array offset over time (PNG at ``path``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tg, eg, ee = np.array(r.true_global), np.array(r.est_global), np.array(r.ee)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.5),
                                  gridspec_kw={"width_ratios": [1.2, 1]})
    ax.plot(tg[:, 0], tg[:, 1], "k-", lw=2.5, label="true magnet path")
    ax.plot(eg[:, 0], eg[:, 1], "r-", lw=1.0, label="estimate: FK(EE) + pose")
    ax.plot(ee[:, 0], ee[:, 1], "b--", lw=1.0, label="EE (array centre), FK of drives")
    wp = getattr(plan, "waypoints_mm", None)
    if wp is not None and len(wp):
        w = np.asarray(wp)
        ax.plot(w[:, 0], w[:, 1], "o", mfc="none", mec="gray", label="waypoints")
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(f"scenario {scenario}: paths seen from above")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    t = np.array(r.t)
    err = np.hypot(eg[:, 0] - tg[:, 0], eg[:, 1] - tg[:, 1])
    off = np.hypot(tg[:, 0] - ee[:, 0], tg[:, 1] - ee[:, 1])
    ax2.plot(t, err, "r-", lw=0.8, label="|estimate - truth| (xy)")
    ax2.plot(t, off, "b-", lw=0.8, alpha=0.6, label="|magnet - array centre| (xy)")
    ax2.axhline(3.0, color="gray", ls=":", label="3 mm deadband")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("mm")
    ax2.set_ylim(0, max(6.0, float(np.percentile(off, 99)) * 1.2))
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="upper right", fontsize=8)
    rm = report.get("tracking", {}).get("rmse_mm")
    if rm:
        ax2.set_title(f"RMSE x {rm['x']:.2f} mm, y {rm['y']:.2f} mm")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _rms(x: np.ndarray) -> float:
    return float(math.sqrt(float(np.mean(np.square(x))))) if len(x) else float("nan")


def _wrap_deg(d: np.ndarray) -> np.ndarray:
    out: np.ndarray = (d + 180.0) % 360.0 - 180.0
    return out


def _axis_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    def vec(angles: np.ndarray) -> np.ndarray:
        th, ph = np.radians(angles[:, 0]), np.radians(angles[:, 1])
        return np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=1)

    dots = np.clip(np.sum(vec(a) * vec(b), axis=1), -1.0, 1.0)
    out: np.ndarray = np.degrees(np.arccos(dots))
    return out
