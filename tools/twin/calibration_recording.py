"""A self-calibration recording from the twin, without the PLC: CAL.csv and its truth.

The robot is commanded through the pattern with the NOMINAL inverse kinematics (as
the controller would), so the recorded EE (the nominal FK of the commanded counts,
i.e. the command itself) carries the robot errors of the error model, as the PLC's FK
does. Between two positions ``move_samples`` samples are taken at intermediate
positions (the move), which the offline fit must drop; at each position
``dwell_samples`` samples are taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import forward_kinematics, inverse_kinematics
from function_blocks.magnetics.calibration_pattern import grid_pattern
from tools.twin.error_model import ErrorModel
from tools.twin.magnet_field import CylinderMagnet
from tools.twin.plant import PhysicsTwin
from tools.twin.scenarios import ScenarioPlan


@dataclass(frozen=True)
class CalibrationRecording:
    """Samples of one pattern and the twin's truth.

    Attributes
    ----------
    t_s
        (S,) s.
    ee_xy_mm
        EE as the controller knows it (nominal FK), (S, 2) mm.
    readings_mT
        (S, n) mT; background removed unless the recording kept it.
    true_gain, true_offset_mT
        The twin's per-sensor gains and offsets, (n,).
    twin
        The twin (its error draw and scenario), for further recordings.
    """

    t_s: np.ndarray
    ee_xy_mm: np.ndarray
    readings_mT: np.ndarray
    true_gain: np.ndarray
    true_offset_mT: np.ndarray
    twin: PhysicsTwin


def record_calibration_pattern(plan: ScenarioPlan, *, geometry: CdprGeometry | None = None,
                               magnet: CylinderMagnet | None = None,
                               error_model: ErrorModel | None = None, seed: int = 0,
                               centre_xy_mm: tuple[float, float] | None = None,
                               half_width_mm: float = 20.0, points_per_side: int = 6,
                               dwell_samples: int = 80, move_samples: int = 3,
                               rate_hz: float = 100.0,
                               baseline_samples: int = 100) -> CalibrationRecording:
    """Record the pattern over the magnet of ``plan`` (its pose at t = 0, held).

    Parameters
    ----------
    plan
        Scenario whose magnet rests (e.g. ``resting`` or ``static``).
    geometry, magnet, error_model, seed
        As for :class:`PhysicsTwin`.
    centre_xy_mm
        Pattern centre; default the home position.
    half_width_mm, points_per_side
        The grid (see :func:`grid_pattern`).
    dwell_samples, move_samples
        Samples at each position, and on the way between two positions.
    rate_hz
        Sample rate, Hz.
    baseline_samples
        Magnet-absent samples averaged and subtracted; 0 keeps the background.
    """
    geom = geometry or CdprGeometry.square_frame()
    twin = PhysicsTwin(geom, magnet, None, plan, error_model, seed)
    q = twin.quantizer
    background = (np.mean([q.to_field_mT(twin.baseline_counts())
                           for _ in range(baseline_samples)], axis=0)
                  if baseline_samples else np.zeros(twin.array.n_sensors))
    centre = geom.home_xy_mm if centre_xy_mm is None else np.asarray(centre_xy_mm)
    pattern = grid_pattern(centre, half_width_mm, points_per_side)
    t_list: list[float] = []
    ee_list: list[np.ndarray] = []
    rows: list[np.ndarray] = []
    t = 0.0
    previous = pattern[0]
    for target in pattern:
        way = [previous + (target - previous) * (j + 1) / (move_samples + 1)
               for j in range(move_samples)] if move_samples else []
        for point in [*way, *([target] * dwell_samples)]:
            counts = np.round(geom.lengths_to_counts(inverse_kinematics(geom, point)))
            twin.step(min(t, plan.duration_s), counts)
            t_list.append(t)
            # What the controller knows: the nominal FK of the drives' whole counts.
            ee_list.append(np.asarray(forward_kinematics(geom, geom.counts_to_lengths(counts)),
                                      dtype=np.float64))
            rows.append(q.to_field_mT(twin.adc_counts()) - background)
            t += 1.0 / rate_hz
        previous = target
    return CalibrationRecording(np.array(t_list), np.array(ee_list), np.array(rows),
                                twin.errors.hall_gain.copy(),
                                twin.errors.hall_offset_mT.copy(), twin)
