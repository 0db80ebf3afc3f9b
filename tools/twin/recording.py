"""Offline recordings of a scenario: READINGS csv for ``plc estimate`` and a truth csv.

READINGS (the recording format of `plc estimate`): header ``t_s,hes00,...,hes24``, Bz in mT with the
background removed (as the PLC does: the mean of ``baseline_samples`` magnet-absent
samples is subtracted), one row per sample.

TRUTH: header ``t_s,x_mm,y_mm,z_mm,theta_deg,phi_deg`` (array frame, the same columns
as ``plc estimate``'s POSES, so the two files compare column by column), then
``gx_mm,gy_mm,gz_mm`` (global magnet centre), ``ee_x_mm,ee_y_mm`` (true EE) and
``scored`` (1 when the sample counts in the scenario's score).

Without a controller offline, the EE either stays at home (``EePolicy.HOME``, the
default for fixed scenarios) or follows the magnet like an ideal tracker with a
deadband (``EePolicy.FOLLOW``, the default for tracking scenarios): when the planar
offset exceeds ``follow_deadband_mm`` the EE is commanded (nominal inverse kinematics,
so the robot errors show) to put the array centre under the magnet.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from function_blocks.acquisition.calibration import channel_name
from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import inverse_kinematics
from runtime.errors import PlcError
from tools.twin.error_model import ErrorModel
from tools.twin.hall_array import HallArray
from tools.twin.magnet_field import CylinderMagnet
from tools.twin.plant import PhysicsTwin
from tools.twin.scenarios import EeMode, Scenario, ScenarioPlan, build_scenario


class EePolicy(Enum):
    """How the EE moves in an offline recording."""

    HOME = "home"
    FOLLOW = "follow"


@dataclass(frozen=True)
class Recording:
    """A recorded scenario.

    Attributes
    ----------
    t_s
        Sample times, (T,) s.
    readings_mT
        Background-removed Bz, (T, n) mT.
    magnet_array_mm
        True magnet centre in the array frame, (T, 3) mm.
    angles_deg
        True theta, phi, (T, 2) deg.
    magnet_global_mm
        True magnet centre, global frame, (T, 3) mm.
    ee_xy_mm
        True EE centre, (T, 2) mm.
    scored
        (T,) BOOL.
    """

    t_s: np.ndarray
    readings_mT: np.ndarray
    magnet_array_mm: np.ndarray
    angles_deg: np.ndarray
    magnet_global_mm: np.ndarray
    ee_xy_mm: np.ndarray
    scored: np.ndarray


def record_scenario(
    scenario: ScenarioPlan | Scenario | str,
    *,
    geometry: CdprGeometry | None = None,
    magnet: CylinderMagnet | None = None,
    array: HallArray | None = None,
    error_model: ErrorModel | None = None,
    seed: int = 0,
    rate_hz: float = 100.0,
    duration_s: float | None = None,
    ee_policy: EePolicy | None = None,
    follow_deadband_mm: float = 3.0,
    baseline_samples: int = 100,
) -> Recording:
    """Run the twin over a scenario and collect background-removed readings and truth.

    Parameters
    ----------
    scenario
        Plan, enum or name (built centred on the geometry's home).
    geometry
        Nominal robot; default ``CdprGeometry.square_frame()``.
    magnet, array, error_model, seed
        As for :class:`PhysicsTwin` (standard error model by default).
    rate_hz
        Sample rate, Hz.
    duration_s
        Length; default the scenario's.
    ee_policy
        Default: HOME for fixed scenarios, FOLLOW for tracking ones.
    follow_deadband_mm
        Planar offset that makes the following EE move, mm.
    baseline_samples
        Magnet-absent samples averaged for the background; 0 leaves the background
        (offsets and Earth field) in the readings.

    Raises
    ------
    ValueError
        For a non-positive rate or sample count.
    """
    if not rate_hz > 0 or baseline_samples < 0:
        raise ValueError(
            f"expected rate_hz > 0 and baseline_samples >= 0, found {rate_hz}, {baseline_samples}"
        )
    geom = geometry or CdprGeometry.square_frame()
    if not isinstance(scenario, ScenarioPlan):
        scenario = build_scenario(scenario, centre_xy_mm=geom.home_xy_mm)
    twin = PhysicsTwin(geom, magnet, array, scenario, error_model, seed)
    policy = ee_policy or (EePolicy.FOLLOW if scenario.ee_mode is EeMode.TRACKING
                           else EePolicy.HOME)
    q = twin.quantizer
    background = np.mean([q.to_field_mT(twin.baseline_counts())
                          for _ in range(baseline_samples)], axis=0) if baseline_samples else 0.0

    total_s = scenario.duration_s if duration_s is None else float(duration_s)
    t = np.arange(int(np.floor(total_s * rate_hz + 1e-9)) + 1) / rate_hz
    n = twin.array.n_sensors
    readings = np.zeros((t.size, n))
    mag_arr = np.zeros((t.size, 3))
    angles = np.zeros((t.size, 2))
    mag_glob = np.zeros((t.size, 3))
    ee = np.zeros((t.size, 2))
    winch = np.zeros(4)
    target = np.array(geom.home_xy_mm, dtype=np.float64)
    for k, tk in enumerate(t):
        if policy is EePolicy.FOLLOW:
            magnet_xy = scenario.pose_at(float(tk)).position_mm[0:2]
            if float(np.hypot(*(magnet_xy - target))) > follow_deadband_mm:
                target = magnet_xy.copy()
                winch = geom.lengths_to_counts(inverse_kinematics(geom, target))
        truth = twin.step(float(tk), winch)
        readings[k] = q.to_field_mT(twin.adc_counts()) - background
        mag_arr[k] = truth.magnet_array_mm
        angles[k] = (truth.theta_deg, truth.phi_deg)
        mag_glob[k] = truth.magnet_global_mm
        ee[k] = truth.ee_xy_mm
    return Recording(t, readings, mag_arr, angles, mag_glob, ee, scenario.scored_at(t))


def write_readings_csv(path: str | Path, t_s: np.ndarray, readings_mT: np.ndarray) -> None:
    """Write a READINGS file: ``t_s,hes00,...``; Bz in mT.

    Raises
    ------
    PlcError
        When the file cannot be written (the OS error is chained).
    """
    t_s = np.asarray(t_s)
    readings_mT = np.asarray(readings_mT)
    if readings_mT.ndim != 2 or readings_mT.shape[0] != t_s.shape[0]:
        raise ValueError(
            f"readings_mT: expected shape ({t_s.shape[0]}, n), found {readings_mT.shape}"
        )
    header = ["t_s"] + [channel_name(i) for i in range(readings_mT.shape[1])]
    rows = ([f"{ti:.6f}"] + [f"{v:.6f}" for v in row] for ti, row in zip(t_s, readings_mT,
                                                                          strict=True))
    _write_csv(path, header, rows)


def write_truth_csv(path: str | Path, rec: Recording) -> None:
    """Write the truth file of a recording (columns in the module docstring).

    Raises
    ------
    PlcError
        When the file cannot be written.
    """
    header = ["t_s", "x_mm", "y_mm", "z_mm", "theta_deg", "phi_deg",
              "gx_mm", "gy_mm", "gz_mm", "ee_x_mm", "ee_y_mm", "scored"]
    rows = (
        [f"{rec.t_s[k]:.6f}"]
        + [f"{v:.6f}" for v in rec.magnet_array_mm[k]]
        + [f"{v:.6f}" for v in rec.angles_deg[k]]
        + [f"{v:.6f}" for v in rec.magnet_global_mm[k]]
        + [f"{v:.6f}" for v in rec.ee_xy_mm[k]]
        + [str(int(rec.scored[k]))]
        for k in range(rec.t_s.size)
    )
    _write_csv(path, header, rows)


def write_scenario_recording(
    scenario: ScenarioPlan | Scenario | str,
    readings_path: str | Path,
    truth_path: str | Path,
    **options: object,
) -> Recording:
    """Record a scenario (options as for :func:`record_scenario`) and write both files."""
    rec = record_scenario(scenario, **options)  # type: ignore[arg-type]
    write_readings_csv(readings_path, rec.t_s, rec.readings_mT)
    write_truth_csv(truth_path, rec)
    return rec


def _write_csv(path: str | Path, header: list[str], rows: object) -> None:
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(rows)  # type: ignore[arg-type]
    except OSError as err:
        raise PlcError(f"cannot write {path}: {err.strerror or err}") from err
