"""Cold start: candidate magnet poses anywhere in the sensing volume, in closed form.

For a point dipole every reading is linear in the moment vector ``mu`` (mT mm^3):
``h_i = a_i^T (3 r r^T - |r|^2 I) / |r|^5 mu`` with ``r = p_i - c``. On a grid of
candidate centres ``c_k`` the best ``mu_k`` is a 3-parameter linear least-squares
problem; all candidates are solved in one batched numpy call. The best few (kept
apart from each other) give centre, axis ``mu/|mu|`` and scale ``|mu| / mu_nominal``,
which the LM refines with the chosen field model.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.field_model import FloatArray
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensing_volume import SensingVolume
from function_blocks.magnetics.sensor_array import SensorArray

_CHUNK_CENTRES = 256
"""Centres whose normal matrices one step inverts."""
_CHUNK_COST = 4
_SEARCH_COST = 4
"""Costs of a chunk of inversions and of the search, in field-model calls (measured:
each takes about as long as four calls of the cylinder model with its Jacobian)."""
_MAX_MASKS = 8
"""Validity masks whose inverses are kept (a mask changes when a channel fails)."""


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
        self._design_t: NDArray[np.float64] = np.ascontiguousarray(design.transpose(0, 2, 1))
        self._inverses: dict[bytes, NDArray[np.float64]] = {}
        # All readings valid is the usual mask: its inverses are made here, not in a cycle.
        for _ in self._inverse_steps(np.ones(pos.shape[0], dtype=bool)):
            pass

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
        steps = self.search_steps(measured, reading_valid, count)
        while True:
            try:
                next(steps)
            except StopIteration as done:
                chosen: list[Candidate] = done.value
                return chosen

    def search_steps(self, measured: FloatArray, reading_valid: NDArray[np.bool_],
                     count: int) -> Generator[int, None, list[Candidate]]:
        """:meth:`candidates` as steps that yield their cost in field-model calls.

        The normal matrices ``A_k^T A_k`` depend only on which readings are valid:
        they are inverted once per validity mask (in chunks of centres, each a step)
        and kept, so that a search with a known mask costs two small matrix products.
        """
        inverse = self._inverses.get(reading_valid.tobytes())
        if inverse is None:
            inverse = yield from self._inverse_steps(reading_valid)
        y = np.where(reading_valid, measured, 0.0)
        aty = self._design_t @ y
        mu = (inverse @ aty[:, :, None])[:, :, 0]
        cost = float(y @ y) - np.einsum("ki,ki->k", mu, aty)
        yield _SEARCH_COST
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

    def _inverse_steps(self, reading_valid: NDArray[np.bool_]
                       ) -> Generator[int, None, NDArray[np.float64]]:
        """Invert the normal matrices of a validity mask, a chunk of centres per step,
        and keep them (the oldest of :data:`_MAX_MASKS` masks is dropped)."""
        inverse = np.empty((self._design.shape[0], 3, 3))
        w = reading_valid.astype(np.float64)
        for lo in range(0, inverse.shape[0], _CHUNK_CENTRES):
            hi = lo + _CHUNK_CENTRES
            ata = (self._design_t[lo:hi] * w) @ self._design[lo:hi]
            # A tiny ridge keeps candidates whose readings are all masked solvable.
            ridge = 1e-12 * np.maximum(np.trace(ata, axis1=1, axis2=2), 1e-300)
            inverse[lo:hi] = np.linalg.inv(ata + ridge[:, None, None] * np.eye(3))
            yield _CHUNK_COST
        if len(self._inverses) >= _MAX_MASKS:
            self._inverses.pop(next(iter(self._inverses)))
        self._inverses[reading_valid.tobytes()] = inverse
        return inverse
