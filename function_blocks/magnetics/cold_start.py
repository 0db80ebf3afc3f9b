"""Cold start: candidate magnet poses anywhere in the sensing volume, in closed form.

For a point dipole every reading is linear in the moment vector ``mu`` (mT mm^3):
``h_i = a_i^T (3 r r^T - |r|^2 I) / |r|^5 mu`` with ``r = p_i - c``. On a grid of
candidate centres ``c_k`` the best ``mu_k`` is a 3-parameter linear least-squares
problem; all candidates are solved in one batched numpy call. The best few (kept
apart from each other) give centre, axis ``mu/|mu|`` and scale ``|mu| / mu_nominal``,
which the LM refines with the chosen field model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.field_model import FloatArray
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensing_volume import SensingVolume
from function_blocks.magnetics.sensor_array import SensorArray


@dataclass(frozen=True)
class Candidate:
    """A cold-start candidate.

    Attributes
    ----------
    pose
        Grid centre and fitted dipole axis.
    moment_mT_mm3
        Fitted ``|mu|`` (mT mm^3).
    cost
        Sum of squared residuals of the linear fit (mT^2).
    """

    pose: Pose
    moment_mT_mm3: float
    cost: float


class ColdStart:
    """Batched linear dipole search over a grid of centres.

    Parameters
    ----------
    array
        Sensor geometry.
    volume
        Box to search.
    step_mm
        Grid spacing (mm).
    """

    def __init__(self, array: SensorArray, volume: SensingVolume, step_mm: float) -> None:
        self.array = array
        self.step_mm = float(step_mm)
        self.centres_mm = volume.grid(step_mm)
        # Candidates never sit on a sensor: the search box is above the array plane in
        # normal use, and a coincident point is pushed off to keep 1/r^5 finite.
        pos = array.positions_mm[array.reading_sensor]
        r = pos[None, :, :] - self.centres_mm[:, None, :]
        r2 = np.maximum(np.einsum("kmi,kmi->km", r, r), 1e-6)
        a = array.reading_axes[None, :, :]
        ar = np.einsum("kmi,kmi->km", np.broadcast_to(a, r.shape), r)
        design = (3.0 * ar[:, :, None] * r - r2[:, :, None] * a) / (r2 ** 2.5)[:, :, None]
        self._design: NDArray[np.float64] = design

    def candidates(self, measured: FloatArray, reading_valid: NDArray[np.bool_],
                   count: int) -> list[Candidate]:
        """Best ``count`` candidates, at least two grid steps apart.

        Parameters
        ----------
        measured
            Readings (mT), shape (M,); entries where ``reading_valid`` is False are
            ignored (they may be NaN).
        reading_valid
            Shape (M,) bool.
        count
            Number of candidates wanted.

        Returns
        -------
        list of Candidate
            Best first; may be shorter than ``count``.
        """
        w = reading_valid.astype(np.float64)
        y = np.where(reading_valid, measured, 0.0)
        design_w = self._design * w[None, :, None]
        ata = np.einsum("kmi,kmj->kij", design_w, self._design)
        aty = np.einsum("kmi,m->ki", design_w, y)
        # A tiny ridge keeps candidates whose readings are all masked solvable.
        ridge = 1e-12 * np.maximum(np.trace(ata, axis1=1, axis2=2), 1e-300)
        ata = ata + ridge[:, None, None] * np.eye(3)
        mu = np.linalg.solve(ata, aty[:, :, None])[:, :, 0]
        cost = float(y @ y) - np.einsum("ki,ki->k", mu, aty)
        order = np.argsort(cost)
        chosen: list[Candidate] = []
        min_sep2 = (2.0 * self.step_mm) ** 2 * 0.99
        for k in order:
            centre = self.centres_mm[k]
            if any(float(np.sum((c.pose.position_mm - centre) ** 2)) < min_sep2 for c in chosen):
                continue
            moment = float(np.linalg.norm(mu[k]))
            if moment <= 0.0 or not np.isfinite(moment):
                continue
            chosen.append(Candidate(Pose(centre.copy(), mu[k] / moment), moment,
                                    float(cost[k])))
            if len(chosen) >= count:
                break
        return chosen
