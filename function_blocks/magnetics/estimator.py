"""Levenberg-Marquardt estimator of a magnet's 5-DOF pose (Eq. 7-9 of the paper)."""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dposv as _dposv

from function_blocks.magnetics.cold_search import ColdSearch
from function_blocks.magnetics.cold_start import ColdStart
from function_blocks.magnetics.estimate_result import EstimateResult, EstimateStatus
from function_blocks.magnetics.estimator_options import EstimatorOptions
from function_blocks.magnetics.field_model import FieldModel, FloatArray
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray

_RAD_TO_DEG = 180.0 / math.pi


_IDENTITY = {5: np.eye(5), 6: np.eye(6)}
"""Right-hand sides of the covariance inversion, by number of parameters."""

_GAUSS_NEWTON_MU = 1e-3
"""Below this Marquardt damping a step is close to the Gauss-Newton step, whose
predicted gain can be trusted to stop on."""


class LmEstimator:
    """Fit a magnet pose to the readings of a sensor array.

    Minimizes ``sum_i (h_i(pose) - measured_i)^2`` over x, y, z (mm), two rotations in
    the tangent plane of the current axis (rad) and, optionally, a moment scale. Each
    iteration solves Marquardt's damped normal equations
    ``(J^T J + mu diag(J^T J)) h = -J^T r`` and adapts ``mu`` by the gain ratio
    (Nielsen's rule); the Jacobian is analytic from the field model.

    Parameters
    ----------
    model
        Field model used for the fit.
    array
        Sensor geometry.
    options
        Tuning; defaults when None.
    """

    def __init__(self, model: FieldModel, array: SensorArray,
                 options: EstimatorOptions | None = None) -> None:
        self.model = model
        self.array = array
        self.options = options or EstimatorOptions()
        self.measurement = MeasurementModel(model, array)
        self._n_params = 6 if self.options.fit_scale else 5
        self._cold: ColdStart | None = None

    @property
    def n_params(self) -> int:
        """Number of fitted parameters (5, or 6 with the moment scale)."""
        return self._n_params

    def cold_start(self) -> ColdStart:
        """The cold-start search, built on first use (its grid costs a few ms)."""
        if self._cold is None:
            self._cold = ColdStart(self.array, self.options.volume,
                                   self.options.cold_grid_step_mm)
        return self._cold

    # -- public entry ------------------------------------------------------------------

    def solve(self, measured: FloatArray, valid: NDArray[np.bool_] | None = None,
              initial: Pose | None = None, initial_scale: float = 1.0) -> EstimateResult:
        """Estimate the pose from one sample.

        Parameters
        ----------
        measured
            Readings (mT): shape (N,) for single-axis sensors, (N, 3) or (3N,) for
            3-axis sensors. Non-finite entries count as invalid.
        valid
            Per-sensor validity, shape (N,) bool; None means all valid.
        initial
            Warm start (usually the last pose); None runs a cold start over the
            sensing volume.
        initial_scale
            Moment scale to start from (used when ``fit_scale``).

        Returns
        -------
        EstimateResult

        Raises
        ------
        ValueError
            When ``measured`` or ``valid`` has the wrong shape.
        """
        y, ok = self._prepare(measured, valid)
        refused = self._refusal(y, ok, initial, initial_scale)
        if isinstance(refused, EstimateResult):
            return refused
        if initial is not None:
            fit = self._lm(y, ok, initial, initial_scale, self.options.max_iterations)
            return self._classify(fit, y, ok, refused, cold=False)
        return ColdSearch(self._cold_steps(y, ok, refused)).run()

    def cold_search(self, measured: FloatArray,
                    valid: NDArray[np.bool_] | None = None) -> ColdSearch:
        """A cold start on one sample that the caller runs a slice at a time.

        The same search as :meth:`solve` without a warm start (same result), cut into
        slices of a bounded number of field-model calls, so that a cyclic task can
        spread it over several cycles instead of overrunning one.

        Parameters
        ----------
        measured, valid
            As :meth:`solve`. The arrays are copied: the search keeps the sample it
            started on while the caller's buffers change.

        Returns
        -------
        ColdSearch
            Advance it with :meth:`ColdSearch.advance` until it returns a result.

        Raises
        ------
        ValueError
            When ``measured`` or ``valid`` has the wrong shape.
        """
        y, ok = self._prepare(measured, valid)
        y = y.copy()
        refused = self._refusal(y, ok, None, 1.0)
        if isinstance(refused, EstimateResult):
            return ColdSearch.finished(refused)
        return ColdSearch(self._cold_steps(y, ok, refused))

    # -- internals ---------------------------------------------------------------------

    def _refusal(self, y: FloatArray, ok: NDArray[np.bool_], initial: Pose | None,
                 initial_scale: float) -> EstimateResult | float:
        """LOST when the sample cannot be fitted (too few readings, no signal), else
        the signal's rms (mT) that the classification needs."""
        n_valid = int(np.count_nonzero(ok))
        if n_valid <= self._n_params:
            start = initial or Pose(np.zeros(3), np.array([0.0, 0.0, 1.0]))
            return self._lost(start, initial_scale,
                              f"{n_valid} valid readings, need more than {self._n_params}")
        used = y if n_valid == y.shape[0] else y[ok]
        signal_rms = math.sqrt(float(used @ used) / n_valid)
        if signal_rms < self.options.min_signal_factor * self.options.noise_floor_mT:
            start = initial or Pose(np.zeros(3), np.array([0.0, 0.0, 1.0]))
            return self._lost(start, initial_scale,
                              f"signal {signal_rms:.4g} mT rms is at the noise level")
        return signal_rms

    def _prepare(self, measured: FloatArray,
                 valid: NDArray[np.bool_] | None) -> tuple[FloatArray, NDArray[np.bool_]]:
        n = self.array.n_sensors
        m = self.array.n_readings
        y = np.asarray(measured, dtype=np.float64)
        if self.array.three_axis and y.shape == (n, 3):
            y = y.reshape(-1)
        if y.shape != (m,):
            want = f"({n}, 3) or ({m},)" if self.array.three_axis else f"({n},)"
            raise ValueError(f"expected measured of shape {want}, found {y.shape}")
        if valid is None:
            ok = np.ones(m, dtype=bool)
        else:
            v = np.asarray(valid, dtype=bool)
            if v.shape != (n,):
                raise ValueError(f"expected valid of shape ({n},), found {v.shape}")
            ok = v[self.array.reading_sensor]
        ok = ok & np.isfinite(y)
        return y, ok

    def _lm(self, y: FloatArray, ok: NDArray[np.bool_], pose: Pose, scale: float,
            max_iterations: int) -> _Fit:
        steps = self._lm_steps(y, ok, pose, scale, max_iterations)
        while True:
            try:
                next(steps)
            except StopIteration as done:
                fit: _Fit = done.value
                return fit

    def _lm_steps(self, y: FloatArray, ok: NDArray[np.bool_], pose: Pose, scale: float,
                  max_iterations: int) -> Generator[int, None, _Fit]:
        """The LM iterations, pausing after each field-model call (yields 1, its cost
        in model calls) so that a cold start can be run a slice at a time."""
        opts = self.options
        n_par = self._n_params
        all_valid = bool(ok.all())
        evaluate = self.measurement.evaluate
        pred, jac_full = evaluate(pose, scale)
        evaluations = 1
        yield 1
        # No copy of the Jacobian: the model overwrites its buffer at the next call,
        # but only a = J^T J and g = J^T r outlive it.
        if all_valid:
            r = pred - y
            jac = jac_full[:, :n_par]
        else:
            r = (pred - y)[ok]
            jac = jac_full[ok, :n_par]
        cost = float(r @ r)
        a = jac.T @ jac
        g = jac.T @ r
        # The 5 x 5 bookkeeping runs on Python floats: each numpy call on such tiny
        # arrays costs more than the arithmetic.
        g_list = g.tolist()
        damp = _marquardt_diagonal(a)
        # Marquardt scaling makes mu dimensionless (mm and rad columns differ by 1e3).
        mu = opts.damping_init
        nu = 2.0
        converged = False
        iterations = 0
        diag_stride = n_par + 1
        # A cost drop this small moves the pose by ~sqrt(cost_tol_noise) standard
        # deviations: further steps only chase the model mismatch (a dipole fitted to
        # a cylinder converges linearly along the flat theta-phi valley).
        cost_floor = opts.cost_tol_noise * opts.noise_floor_mT**2
        step_tol_mm = opts.step_tol_mm
        step_tol_rad = opts.step_tol_rad
        while iterations < max_iterations:
            iterations += 1
            mu_damp = [mu * d for d in damp]
            damped = a.copy()
            damped.flat[::diag_stride] += mu_damp
            # The damped matrix is symmetric positive definite (mu > 0, damp > 0):
            # one LAPACK Cholesky solve (~1 us) instead of np.linalg.solve (~4 us).
            x, info = _dposv(damped, g)[1:]
            if info != 0:
                mu *= nu
                nu *= 2.0
                continue
            hs = [-v for v in x.tolist()]
            step_pos = max(abs(hs[0]), abs(hs[1]), abs(hs[2]))
            step_ang = max(abs(hs[3]), abs(hs[4]))
            predicted = 0.0
            for h_k, md_k, g_k in zip(hs, mu_damp, g_list, strict=True):
                predicted += h_k * (md_k * h_k - g_k)
            if (step_pos < step_tol_mm and step_ang < step_tol_rad) or (
                    mu <= _GAUSS_NEWTON_MU and 0.0 <= predicted <= cost_floor):
                # A step this small (in mm and rad, or, for an all but undamped
                # Gauss-Newton step, in what it would gain: a fraction of one noise
                # variance) is where the linear model is exact to rounding of the
                # noise, so it is taken without another model call.
                pose = pose.moved(hs[0:3], hs[3:5])
                if n_par == 6:
                    scale += hs[5]
                converged = True
                break
            new_scale = scale + hs[5] if n_par == 6 else scale
            if new_scale <= 0.0:
                mu *= nu
                nu *= 2.0
                continue
            new_pose = pose.moved(hs[0:3], hs[3:5])
            pred_n, jac_full = evaluate(new_pose, new_scale)
            evaluations += 1
            yield 1
            r_n = pred_n - y if all_valid else (pred_n - y)[ok]
            cost_n = float(r_n @ r_n)
            gain = (cost - cost_n) / predicted if predicted > 0.0 else -1.0
            if gain > 0.0:
                reduction = cost - cost_n
                pose, scale, r, cost = new_pose, new_scale, r_n, cost_n
                jac = jac_full[:, :n_par] if all_valid else jac_full[ok, :n_par]
                a = jac.T @ jac
                g = jac.T @ r
                g_list = g.tolist()
                damp = _marquardt_diagonal(a)
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3)
                nu = 2.0
                if reduction <= max(opts.cost_rel_tol * cost_n, cost_floor):
                    converged = True
                    break
            else:
                mu *= nu
                nu *= 2.0
        return _Fit(pose, scale, cost, int(r.size), iterations, evaluations, converged, a)

    def _cold_steps(self, y: FloatArray, ok: NDArray[np.bool_],
                    signal_rms: float) -> Generator[int, None, EstimateResult]:
        """The cold start: the grid search, then the LM refinement of each candidate,
        pausing after each step."""
        opts = self.options
        nominal = self.model.dipole_moment_mT_mm3
        best: _Fit | None = None
        evaluations = 0
        candidates = yield from self.cold_start().search_steps(y, ok, opts.cold_candidates)
        for cand in candidates:
            scale = cand.moment_mT_mm3 / nominal if opts.fit_scale else 1.0
            fit = yield from self._lm_steps(y, ok, cand.pose, scale, opts.cold_max_iterations)
            evaluations += fit.evaluations
            inside = opts.volume.contains(fit.pose.position_mm, opts.volume_margin_mm)
            if best is None or (inside, -fit.cost) > (
                    opts.volume.contains(best.pose.position_mm, opts.volume_margin_mm),
                    -best.cost):
                best = fit
        if best is None:
            return self._lost(Pose(np.zeros(3), np.array([0.0, 0.0, 1.0])), 1.0,
                              "cold start found no candidate")
        best.evaluations = evaluations
        return self._classify(best, y, ok, signal_rms, cold=True)

    def _classify(self, fit: _Fit, y: FloatArray, ok: NDArray[np.bool_],
                  signal_rms: float, cold: bool) -> EstimateResult:
        opts = self.options
        m = fit.n_used
        rms = math.sqrt(fit.cost / m)
        threshold = (opts.lost_noise_factor * opts.noise_floor_mT
                     + opts.lost_relative * signal_rms)
        status = EstimateStatus.OK if fit.converged else EstimateStatus.NOT_CONVERGED
        message = "" if fit.converged else f"no convergence in {fit.iterations} iterations"
        if rms > threshold:
            status = EstimateStatus.LOST
            message = f"residual {rms:.4g} mT rms above {threshold:.4g} mT"
        elif not opts.volume.contains(fit.pose.position_mm, opts.volume_margin_mm):
            status = EstimateStatus.LOST
            p = fit.pose.position_mm
            message = f"pose ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm outside the sensing volume"
        dof = max(m - self._n_params, 1)
        sigma2 = opts.noise_mT**2 if opts.noise_mT is not None else fit.cost / dof
        covariance = pose_covariance(fit.pose, fit.normal_matrix, sigma2)
        return EstimateResult(fit.pose, fit.scale, rms, fit.iterations, status, covariance,
                              fit.cost, fit.evaluations, cold, message)

    def _lost(self, pose: Pose, scale: float, message: str) -> EstimateResult:
        cov = np.full((5, 5), np.inf)
        return EstimateResult(pose, scale, math.inf, 0, EstimateStatus.LOST, cov, math.inf,
                              0, False, message)


def _marquardt_diagonal(a: FloatArray) -> list[float]:
    """``diag(J^T J)`` floored at 1e-12 of its largest entry, as Python floats.

    The floor keeps the damping positive for a parameter the readings do not see.
    """
    diag = a.diagonal().tolist()
    floor = 1e-12 * max(diag) + 1e-300
    return [d if d > floor else floor for d in diag]


class _Fit:
    """Outcome of one LM run (internal)."""

    __slots__ = ("converged", "cost", "evaluations", "iterations", "n_used",
                 "normal_matrix", "pose", "scale")

    def __init__(self, pose: Pose, scale: float, cost: float, n_used: int, iterations: int,
                 evaluations: int, converged: bool, normal_matrix: FloatArray) -> None:
        self.pose = pose
        self.scale = scale
        self.cost = cost
        self.n_used = n_used
        self.iterations = iterations
        self.evaluations = evaluations
        self.converged = converged
        self.normal_matrix = normal_matrix


def pose_covariance(pose: Pose, normal_matrix: FloatArray, sigma2: float) -> FloatArray:
    """Covariance of (x, y, z, theta, phi) from the solver's normal matrix.

    Parameters
    ----------
    pose
        Pose whose tangent basis the normal matrix uses.
    normal_matrix
        ``J^T J`` in solver parameters (mm, rad[, scale]), shape (P, P), P = 5 or 6.
    sigma2
        Reading noise variance (mT^2).

    Returns
    -------
    numpy.ndarray
        Shape (5, 5), mm^2 / mm deg / deg^2 (the scale is marginalized out).
    """
    n_par = normal_matrix.shape[0]
    # sigma^2 (J^T J)^-1 by a Cholesky solve against the identity (J^T J is symmetric
    # positive definite unless a parameter is unobservable); the pseudo-inverse
    # covers that case.
    inverse, info = _dposv(normal_matrix, _IDENTITY[n_par])[1:]
    if info != 0:
        inverse = np.linalg.pinv(normal_matrix)
    cov_par = sigma2 * inverse
    (j00, j01), (j10, j11) = pose.angle_jacobian().tolist()
    pad = [0.0] * (n_par - 5)
    transform = np.array([
        [1.0, 0.0, 0.0, 0.0, 0.0, *pad],
        [0.0, 1.0, 0.0, 0.0, 0.0, *pad],
        [0.0, 0.0, 1.0, 0.0, 0.0, *pad],
        [0.0, 0.0, 0.0, _RAD_TO_DEG * j00, _RAD_TO_DEG * j01, *pad],
        [0.0, 0.0, 0.0, _RAD_TO_DEG * j10, _RAD_TO_DEG * j11, *pad]])
    out: FloatArray = transform @ cov_par @ transform.T
    return out
