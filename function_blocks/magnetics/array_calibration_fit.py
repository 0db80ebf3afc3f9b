"""Self-calibration of a Hall array: per-channel gain and offset jointly with the magnet.

The magnet rests on the bed; the robot moves the array through ``K`` known planar
translations ``t_k`` (FK of the drive feedback). At each position the averaged reading
of channel ``i`` is modelled as::

    y_ki = g_i * h_i(P - t_k, axis) + o_i

with ``h`` the exact field model at the configured remanence, ``P`` the magnet centre
in the bed (global) frame, ``axis`` its magnetization axis, ``g_i`` the sensor's gain
and ``o_i`` its residual offset (mT, what the baseline did not remove). One
Levenberg-Marquardt bundle fit estimates the 5 pose parameters and the ``2 n`` channel
parameters from the ``K n`` readings with the analytic Jacobian of the model.

Scale ambiguity: ``g_i`` and the moment enter as a product, so one of them must be
fixed. :class:`ScaleConstraint.FIXED_MOMENT` (the default) fixes the moment to the
configured remanence: the gains then also absorb any error of the configured Br, which
is what the pose estimator needs when it tracks the same magnet with the same Br.
:class:`ScaleConstraint.MEAN_GAIN` fixes the mean gain of the fitted channels to 1
and reports the moment scale (for a calibration magnet of unknown strength). The two
are the same fit (the model is invariant under ``g -> g / c, moment -> c moment``);
the second is obtained from the first by that reparametrization, covariance included.

Broken channels: a channel whose readings are all missing or do not vary is DEAD and
left out of the fit; after a first fit, channels with a gain far from 1 or a residual
far above the others are flagged and the fit is repeated without them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from function_blocks.magnetics.estimate_result import EstimateStatus
from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.field_model import FieldModel, FloatArray
from function_blocks.magnetics.measurement_model import MeasurementModel
from function_blocks.magnetics.pose import Pose
from function_blocks.magnetics.sensor_array import SensorArray
from runtime.errors import PlcError

N_POSE = 5
"""Pose parameters: x, y, z (mm) and two tangent-plane rotations (rad)."""

N_MAP = 4
"""Translation map parameters: the 2 x 2 matrix A of ``t' = t + A (t - centre)``."""


class CalibrationFitError(PlcError):
    """The recording cannot give a trustworthy calibration (the message says why)."""


class ScaleConstraint(Enum):
    """How the gain / moment ambiguity is fixed."""

    FIXED_MOMENT = "fixed-moment"
    """Moment = the configured remanence; gains are absolute for that magnet."""
    MEAN_GAIN = "mean-gain"
    """Mean gain of the fitted channels = 1; the moment scale is fitted."""


class ChannelFlag(Enum):
    """Verdict on one channel."""

    OK = "ok"
    DEAD = "dead"
    """No finite reading, or readings that do not change with the array position."""
    GAIN_OFF = "gain_off"
    """Fitted gain further from 1 than ``gain_tolerance``."""
    HIGH_RESIDUAL = "high_residual"
    """Residual far above the other channels' (a broken or misplaced sensor)."""


@dataclass(frozen=True)
class CalibrationFitOptions:
    """Tuning and the thresholds of the checks.

    Attributes
    ----------
    scale
        How the gain / moment ambiguity is fixed.
    min_positions
        Fewer array positions than this is an error.
    min_peak_mT
        The largest |reading| of the recording must exceed this (else the magnet is out
        of the array's reach), mT.
    min_span_mT
        A channel whose readings span less than this over the positions is DEAD, mT.
    gain_tolerance
        ``|g - 1|`` above this flags GAIN_OFF (0.1 = 10 %).
    residual_factor
        A channel rms residual above this times the median channel residual (and
        above ``residual_floor_mT``) flags HIGH_RESIDUAL.
    residual_floor_mT
        Residuals below this never flag a channel (noise-level data), mT.
    max_flagged
        More flagged channels than this is an error (the fit cannot be trusted).
    max_iterations
        LM iterations per fit.
    fit_translation_map
        Also fit a 2 x 2 linear map of the translations about their centre (the local
        scale, rotation and shear of the robot's forward-kinematics error: anchor and
        drum errors make the FK positions off by a few hundredths of a mm across the
        pattern, which would otherwise end up in the gains).
    """

    scale: ScaleConstraint = ScaleConstraint.FIXED_MOMENT
    min_positions: int = 9
    min_peak_mT: float = 0.5
    min_span_mT: float = 1e-3
    gain_tolerance: float = 0.1
    residual_factor: float = 5.0
    residual_floor_mT: float = 0.01
    max_flagged: int = 5
    max_iterations: int = 100
    fit_translation_map: bool = True


@dataclass(frozen=True)
class ArrayCalibration:
    """Result of :func:`fit_array_calibration`.

    Attributes
    ----------
    sensor_gain
        Fitted gain of each channel (reading / true field), (n,); 1 for DEAD channels.
    sensor_gain_sigma
        Standard deviation of each gain, (n,); nan for channels not fitted.
    offset_mT
        Fitted residual offset of each channel, (n,) mT (0 when not fitted).
    offset_sigma_mT
        Its standard deviation, (n,) mT.
    flags
        Verdict per channel, n entries.
    channel_residual_mT
        RMS residual of each channel over the positions, (n,) mT (nan when DEAD).
    residual_rms_mT
        RMS residual of all fitted readings, mT.
    pose
        Magnet pose in the bed frame (the frame of the translations).
    pose_sigma
        Standard deviations of (x, y, z) mm and (theta, phi) deg, (5,).
    moment_scale, moment_scale_sigma
        Moment / configured moment (1 and 0 under FIXED_MOMENT).
    scale
        The constraint used.
    positions
        Array positions used.
    iterations
        LM iterations of the final fit.
    translation_map, translation_map_sigma
        Fitted ``A`` of ``t_true = t + A (t - centre)`` and its standard deviations,
        (2, 2) (zeros when not fitted).
    """

    sensor_gain: FloatArray
    sensor_gain_sigma: FloatArray
    offset_mT: FloatArray
    offset_sigma_mT: FloatArray
    flags: tuple[ChannelFlag, ...]
    channel_residual_mT: FloatArray
    residual_rms_mT: float
    pose: Pose
    pose_sigma: FloatArray
    moment_scale: float
    moment_scale_sigma: float
    scale: ScaleConstraint
    positions: int
    iterations: int
    translation_map: FloatArray
    translation_map_sigma: FloatArray

    @property
    def gain_correction(self) -> FloatArray:
        """What the acquisition block multiplies by: ``1 / sensor_gain``, (n,)."""
        out: FloatArray = 1.0 / self.sensor_gain
        return out

    def correct(self, readings_mT: FloatArray) -> FloatArray:
        """Readings with the calibration applied: ``(y - offset) / gain``, same shape."""
        out: FloatArray = (np.asarray(readings_mT, dtype=np.float64) - self.offset_mT) \
            / self.sensor_gain
        return out

    def flagged(self) -> list[int]:
        """Indices of the channels not OK."""
        return [i for i, f in enumerate(self.flags) if f is not ChannelFlag.OK]


def fit_array_calibration(model: FieldModel, array: SensorArray, ee_xy_mm: FloatArray,
                          readings_mT: FloatArray,
                          options: CalibrationFitOptions | None = None,
                          initial: Pose | None = None) -> ArrayCalibration:
    """Fit gains, offsets and the magnet pose to readings at known array translations.

    Parameters
    ----------
    model
        Field model of the magnet at its configured remanence.
    array
        Single-axis sensor geometry in the array frame (n sensors).
    ee_xy_mm
        Array translation of each position in the bed plane, (K, 2) mm.
    readings_mT
        Averaged reading of each channel at each position, (K, n) mT, background
        removed; nan for a missing reading.
    options
        Thresholds and the scale constraint; defaults when None.
    initial
        Starting pose in the bed frame; None estimates it from the strongest positions.

    Returns
    -------
    ArrayCalibration

    Raises
    ------
    CalibrationFitError
        Too few positions, no magnet within reach, too many broken channels, or a fit
        that does not converge.
    """
    opts = options or CalibrationFitOptions()
    if array.three_axis:
        raise CalibrationFitError("the self-calibration fits single-axis (Bz) arrays only")
    ee = np.asarray(ee_xy_mm, dtype=np.float64)
    y = np.asarray(readings_mT, dtype=np.float64)
    n = array.n_sensors
    if ee.ndim != 2 or ee.shape[1] != 2:
        raise CalibrationFitError(f"expected translations of shape (K, 2), found {ee.shape}")
    if y.shape != (ee.shape[0], n):
        raise CalibrationFitError(
            f"expected readings of shape ({ee.shape[0]}, {n}), found {y.shape}")
    k = ee.shape[0]
    if k < opts.min_positions:
        raise CalibrationFitError(
            f"{k} array positions, need at least {opts.min_positions}: record a larger "
            "pattern")
    spread = float(np.max(np.ptp(ee, axis=0))) if k else 0.0
    if spread < array_pitch(array):
        raise CalibrationFitError(
            f"the array positions span {spread:.2f} mm, less than one sensor pitch: the "
            "gains cannot be told from the magnet's pose")
    finite = np.isfinite(y)
    peak = float(np.max(np.abs(np.where(finite, y, 0.0)))) if finite.any() else 0.0
    if peak < opts.min_peak_mT:
        raise CalibrationFitError(
            f"the largest reading is {peak:.4g} mT (< {opts.min_peak_mT:g} mT): the magnet "
            "is out of the array's reach, or the field was not recorded")
    flags = [ChannelFlag.OK] * n
    for i in range(n):
        col = y[finite[:, i], i]
        if col.size < max(3, k // 2) or float(np.ptp(col)) < opts.min_span_mT:
            flags[i] = ChannelFlag.DEAD
    start = initial if initial is not None else _initial_pose(model, array, ee, y, flags)
    use = np.array([f is ChannelFlag.OK for f in flags])
    fit = _bundle(model, array, ee, y, use, start, opts.max_iterations,
                  opts.fit_translation_map)
    # Second pass without the channels the first one finds broken.
    med = float(np.median(fit.channel_rms[use])) if use.any() else 0.0
    limit = max(opts.residual_factor * med, opts.residual_floor_mT)
    changed = False
    for i in (int(j) for j in np.flatnonzero(use)):
        if abs(fit.gain[i] - 1.0) > opts.gain_tolerance:
            flags[i] = ChannelFlag.GAIN_OFF
        elif fit.channel_rms[i] > limit:
            flags[i] = ChannelFlag.HIGH_RESIDUAL
        else:
            continue
        changed = True
    n_flagged = sum(f is not ChannelFlag.OK for f in flags)
    if n_flagged > opts.max_flagged:
        names = ", ".join(f"{array.names[i]} ({f.value})" for i, f in enumerate(flags)
                          if f is not ChannelFlag.OK)
        raise CalibrationFitError(
            f"{n_flagged} channels look broken (limit {opts.max_flagged}): {names}; check "
            "the wiring, the baseline and that the magnet stayed still")
    if changed:
        first_rms = fit.channel_rms
        use = np.array([f is ChannelFlag.OK for f in flags])
        fit = _bundle(model, array, ee, y, use, fit.pose, opts.max_iterations,
                      opts.fit_translation_map)
        _fill_excluded(fit, model, array, ee, y, flags, first_rms)
    return _result(fit, flags, use, opts.scale, k, array)


def array_pitch(array: SensorArray) -> float:
    """Smallest distance between two sensors of the array, mm."""
    p = array.positions_mm
    if p.shape[0] < 2:
        return 0.0
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    return float(np.min(d[np.triu_indices(p.shape[0], 1)]))


def _fill_excluded(fit: _Fit, model: FieldModel, array: SensorArray, ee: FloatArray,
                   y: FloatArray, flags: list[ChannelFlag], first_rms: FloatArray) -> None:
    """Gain and offset of each flagged (not DEAD) channel by a line fit at the final pose.

    They are reported (a sensor with a large but steady gain error is still usable)
    without having pulled the pose.
    """
    mapped = _mapped(ee, fit.centre, fit.translation_map)
    h, _ = _predict(MeasurementModel(model, array), fit.pose, mapped, False)
    for i, flag in enumerate(flags):
        if flag in (ChannelFlag.OK, ChannelFlag.DEAD):
            continue
        ok = np.isfinite(y[:, i])
        design = np.column_stack([h[ok, i], np.ones(int(ok.sum()))])
        (g, o), *_ = np.linalg.lstsq(design, y[ok, i], rcond=None)
        if g > 0:
            fit.gain[i], fit.offset[i] = float(g), float(o)
        fit.channel_rms[i] = first_rms[i]


@dataclass(eq=False)
class _Fit:
    """State of one bundle fit (gains and offsets for every channel, used or not)."""

    pose: Pose
    gain: FloatArray
    offset: FloatArray
    normal: FloatArray
    sigma2: float
    channel_rms: FloatArray
    rms: float
    iterations: int
    translation_map: FloatArray
    centre: FloatArray
    n_geo: int


def _initial_pose(model: FieldModel, array: SensorArray, ee: FloatArray, y: FloatArray,
                  flags: list[ChannelFlag]) -> Pose:
    """Median of single-position cold-start estimates at the strongest positions."""
    estimator = LmEstimator(model, array)
    valid_channels = np.array([f is ChannelFlag.OK for f in flags])
    strength = np.nanmax(np.abs(np.where(np.isfinite(y), y, 0.0)), axis=1)
    order = np.argsort(-strength)[:5]
    positions = []
    axes = []
    for idx in order:
        row = y[idx]
        result = estimator.solve(row, valid_channels & np.isfinite(row))
        if result.status is EstimateStatus.LOST:
            continue
        p = result.pose.position_mm.copy()
        p[0:2] += ee[idx]
        positions.append(p)
        axes.append(result.pose.axis)
    if not positions:
        raise CalibrationFitError(
            "no array position gives a pose estimate of the magnet: it is out of the "
            "array's reach or the readings are not a magnet's field")
    axis = np.median(np.array(axes), axis=0)
    if not np.linalg.norm(axis) > 1e-9:
        axis = axes[0]
    return Pose(np.median(np.array(positions), axis=0), axis)


def _predict(mm: MeasurementModel, pose: Pose, ee: FloatArray,
             jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
    """Model readings (K, n) at unit gain and, optionally, their pose Jacobian (K, n, 5).

    ``ee`` are the (corrected) translations; the pose columns are d/d(magnet centre)
    and the two tangent rotations.
    """
    k = ee.shape[0]
    n = mm.array.n_sensors
    h = np.empty((k, n))
    jac = np.empty((k, n, N_POSE)) if jacobian else None
    for idx in range(k):
        shifted = pose.position_mm.copy()
        shifted[0:2] -= ee[idx]
        local = Pose.from_checked(shifted, pose.axis)
        if jac is None:
            h[idx] = mm.predict(local)
        else:
            readings, j = mm.evaluate(local)
            h[idx] = readings
            jac[idx] = j[:, :N_POSE]
    return h, jac


def _mapped(ee: FloatArray, centre: FloatArray, a: FloatArray) -> FloatArray:
    """Translations through the map ``t' = t + A (t - centre)``, (K, 2) mm."""
    out: FloatArray = ee + (ee - centre) @ a.T
    return out


def _geometry_columns(jac: FloatArray, ee: FloatArray, centre: FloatArray,
                      fit_map: bool) -> FloatArray:
    """Pose columns, plus ``d/dA_ab = -dh/dP_a (t - centre)_b`` with the map, (K, n, G)."""
    if not fit_map:
        return jac
    c = ee - centre                                          # (K, 2)
    cols = [-jac[:, :, a] * c[:, b][:, None] for a in range(2) for b in range(2)]
    out: FloatArray = np.concatenate([jac, np.stack(cols, axis=2)], axis=2)
    return out


def _bundle(model: FieldModel, array: SensorArray, ee: FloatArray, y: FloatArray,
            use: NDArray[np.bool_], start: Pose, max_iterations: int,
            fit_map: bool) -> _Fit:
    """Marquardt's damped Gauss-Newton on pose, map, gains and offsets of used channels."""
    mm = MeasurementModel(model, array)
    n = array.n_sensors
    ch = np.flatnonzero(use)
    nu = ch.size
    if nu < 6:
        raise CalibrationFitError(f"only {nu} usable channels; need at least 6")
    yu = y[:, ch]
    w = np.isfinite(yu).astype(np.float64)
    yz = np.where(w > 0, yu, 0.0)
    m = int(np.count_nonzero(w))
    n_geo = N_POSE + (N_MAP if fit_map else 0)
    n_par = n_geo + 2 * nu
    if m <= n_par:
        raise CalibrationFitError(
            f"{m} readings for {n_par} unknowns: record more positions")
    centre = ee.mean(axis=0)
    pose = start
    amap = np.zeros((2, 2))
    gain = np.ones(nu)
    h0, _ = _predict(mm, pose, ee, False)
    # Offsets start at the per-channel mean misfit: the LM then starts close.
    offset = np.sum((yz - h0[:, ch]) * w, axis=0) / np.maximum(np.sum(w, axis=0), 1)

    def residual(p: Pose, a: FloatArray, g: FloatArray,
                 o: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        h, jac = _predict(mm, p, _mapped(ee, centre, a), True)
        assert jac is not None
        r = (g * h[:, ch] + o - yz) * w
        return r, h[:, ch], _geometry_columns(jac[:, ch, :], ee, centre, fit_map)

    r, h, jac = residual(pose, amap, gain, offset)
    cost = float(np.sum(r * r))
    mu = 1e-3
    nu_factor = 2.0
    iterations = 0
    for iterations in range(1, max_iterations + 1):  # noqa: B007 (reported)
        a, grad = _normal_equations(jac, h, w, gain, r, nu)
        diag = np.maximum(np.diag(a), 1e-12)
        try:
            step: FloatArray = np.negative(np.linalg.solve(a + mu * np.diag(diag), grad))
        except np.linalg.LinAlgError:
            mu *= nu_factor
            nu_factor *= 2.0
            continue
        new_pose = pose.moved(step[0:3], step[3:5])
        new_map = amap + (step[N_POSE:n_geo].reshape(2, 2) if fit_map else 0.0)
        new_gain = gain + step[n_geo:n_geo + nu]
        new_offset = offset + step[n_geo + nu:]
        r2, h2, jac2 = residual(new_pose, new_map, new_gain, new_offset)
        new_cost = float(np.sum(r2 * r2))
        predicted = float(step @ (mu * diag * step - grad))
        rho = (cost - new_cost) / predicted if predicted > 0 else -1.0
        if rho > 0:
            small_step = (float(np.max(np.abs(step[0:3]))) < 1e-7
                          and float(np.max(np.abs(step[n_geo:]))) < 1e-10)
            converged = cost - new_cost <= 1e-12 * max(cost, 1e-30) or small_step
            pose, amap, gain, offset = new_pose, new_map, new_gain, new_offset
            r, h, jac, cost = r2, h2, jac2, new_cost
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu_factor = 2.0
            if converged:
                break
        else:
            mu *= nu_factor
            nu_factor *= 2.0
            if mu > 1e12:
                break
    else:
        raise CalibrationFitError(
            f"the bundle fit did not converge in {max_iterations} iterations (residual "
            f"{math.sqrt(cost / m):.4g} mT rms): is the magnet still and within reach?")
    a, _ = _normal_equations(jac, h, w, gain, r, nu)
    sigma2 = cost / max(m - n_par, 1)
    counts = np.maximum(np.sum(w, axis=0), 1)
    channel_rms = np.full(n, np.nan)
    channel_rms[ch] = np.sqrt(np.sum(r * r, axis=0) / counts)
    full_gain = np.ones(n)
    full_gain[ch] = gain
    full_offset = np.zeros(n)
    full_offset[ch] = offset
    return _Fit(pose, full_gain, full_offset, a, sigma2, channel_rms,
                math.sqrt(cost / m), iterations, amap, centre, n_geo)


def _normal_equations(jac: FloatArray, h: FloatArray, w: FloatArray, gain: FloatArray,
                      r: FloatArray, nu: int) -> tuple[FloatArray, FloatArray]:
    """``J^T J`` and ``J^T r`` of the bundle, from its block structure.

    Each reading ``(k, i)`` depends on the G geometry parameters (columns
    ``g_i dh/dgeo``), on its own gain (``h``) and on its own offset (1), so the gain
    and offset blocks are diagonal and the normal matrix is assembled without the
    dense (K n, G + 2 n) Jacobian.
    """
    n_geo = jac.shape[2]
    jp = jac * (gain * w)[:, :, None]                       # (K, nu, G)
    hw = h * w
    n_par = n_geo + 2 * nu
    a = np.zeros((n_par, n_par))
    g0, o0 = n_geo, n_geo + nu
    a[:g0, :g0] = np.einsum("kip,kiq->pq", jp, jp)
    a_pg = np.einsum("kip,ki->pi", jp, hw)                  # (G, nu)
    a_po = np.einsum("kip,ki->pi", jp, w)
    a[:g0, g0:o0] = a_pg
    a[g0:o0, :g0] = a_pg.T
    a[:g0, o0:] = a_po
    a[o0:, :g0] = a_po.T
    idx = np.arange(nu)
    a[g0 + idx, g0 + idx] = np.sum(hw * hw, axis=0)
    a[o0 + idx, o0 + idx] = np.sum(w, axis=0)
    a[g0 + idx, o0 + idx] = np.sum(hw * w, axis=0)
    a[o0 + idx, g0 + idx] = np.sum(hw * w, axis=0)
    grad = np.concatenate([np.einsum("kip,ki->p", jp, r), np.sum(hw * r, axis=0),
                           np.sum(w * r, axis=0)])
    return a, grad


def _result(fit: _Fit, flags: list[ChannelFlag], use: NDArray[np.bool_],
            scale: ScaleConstraint, positions: int, array: SensorArray) -> ArrayCalibration:
    """Covariance, the scale constraint and the per-channel figures."""
    n = array.n_sensors
    ch = np.flatnonzero(use)
    nu = ch.size
    try:
        cov = np.linalg.inv(fit.normal) * fit.sigma2
    except np.linalg.LinAlgError as err:
        raise CalibrationFitError(
            "the fit is singular: the pattern does not separate the gains from the "
            "magnet's pose (use more, wider-spread positions)") from err
    g = fit.gain[ch]
    g0 = fit.n_geo
    moment, moment_sigma = 1.0, 0.0
    if scale is ScaleConstraint.MEAN_GAIN:
        # (pose, g, o) -> (pose, c = mean g, g / c, o): the model is unchanged and the
        # covariance follows the linearized map.
        c = float(np.mean(g))
        t = np.zeros((g0 + 1 + 2 * nu, g0 + 2 * nu))
        t[:g0, :g0] = np.eye(g0)
        t[g0, g0:g0 + nu] = 1.0 / nu
        t[g0 + 1:g0 + 1 + nu, g0:g0 + nu] = (
            np.eye(nu) / c - np.outer(g, np.ones(nu)) / (nu * c * c))
        t[g0 + 1 + nu:, g0 + nu:] = np.eye(nu)
        cov_t = t @ cov @ t.T
        moment, moment_sigma = c, math.sqrt(max(cov_t[g0, g0], 0.0))
        g = g / c
        var_g = np.diag(cov_t)[g0 + 1:g0 + 1 + nu]
    else:
        var_g = np.diag(cov)[g0:g0 + nu]
    var_o = np.diag(cov)[g0 + nu:]
    gain = fit.gain.copy()
    if scale is ScaleConstraint.MEAN_GAIN:
        gain /= moment
    gain[ch] = g
    gain_sigma = np.full(n, np.nan)
    gain_sigma[ch] = np.sqrt(np.clip(var_g, 0.0, None))
    offset = fit.offset.copy()
    offset_sigma = np.full(n, np.nan)
    offset_sigma[ch] = np.sqrt(np.clip(var_o, 0.0, None))
    pc = cov[:N_POSE, :N_POSE]
    ang = fit.pose.angle_jacobian()
    rot = ang @ pc[3:5, 3:5] @ ang.T
    pose_sigma = np.concatenate([np.sqrt(np.clip(np.diag(pc)[0:3], 0.0, None)),
                                 np.degrees(np.sqrt(np.clip(np.diag(rot), 0.0, None)))])
    return ArrayCalibration(
        sensor_gain=gain, sensor_gain_sigma=gain_sigma, offset_mT=offset,
        offset_sigma_mT=offset_sigma, flags=tuple(flags),
        channel_residual_mT=fit.channel_rms, residual_rms_mT=fit.rms, pose=fit.pose,
        pose_sigma=pose_sigma, moment_scale=moment, moment_scale_sigma=moment_sigma,
        scale=scale, positions=positions, iterations=fit.iterations,
        translation_map=fit.translation_map.copy(),
        translation_map_sigma=np.sqrt(np.clip(np.diag(cov)[N_POSE:g0], 0.0, None)).reshape(
            2, 2) if g0 > N_POSE else np.zeros((2, 2)))
