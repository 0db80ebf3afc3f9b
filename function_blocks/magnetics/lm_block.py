"""Function block LmPoseEstimator: Hall readings in, magnet pose out, every cycle."""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from function_blocks.magnetics.cold_search import ColdSearch
from function_blocks.magnetics.estimate_result import EstimateResult, EstimateStatus
from function_blocks.magnetics.estimator import LmEstimator
from function_blocks.magnetics.estimator_options import EstimatorOptions
from function_blocks.magnetics.magnet_array_block import MagnetArrayBlock
from function_blocks.magnetics.sensing_volume import SensingVolume
from function_blocks.magnetics.tracker import PoseTracker
from runtime.faults import Severity
from runtime.function_block import CycleContext, Input, Output, Param
from runtime.iec_types import IecType
from runtime.process_image import Quality


class SensorMode(Enum):
    """What each sensor of the array reads."""

    BZ = "bz"
    """One reading per sensor, Bz (the paper's board)."""
    XYZ = "xyz"
    """Three readings per sensor, (Bx, By, Bz), sensor-major."""


class LmPoseEstimator(MagnetArrayBlock):
    """Estimate the pose of the capsule magnet from the filtered Hall field.

    Warm-starts each cycle from the last pose; on the first cycle, after ``reset_track``
    and after losing the track it cold-starts over the sensing volume (at the cycle
    after the loss, so that no cycle pays for two solves). A cold start costs several
    warm solves, so it is spread over cycles: at most
    ``cold_start_evaluations_per_cycle`` field-model calls per cycle (a warm solve
    takes 2-4; the grid search costs about four), while ``searching`` is True;
    the cycle it ends in also warm-solves the present sample from what it found. While
    the track is lost the pose outputs hold their last good values and ``ok`` is
    False; losing the track raises a WARNING fault ``track_lost`` once per loss.
    """

    field_mT = Input[np.ndarray](IecType.LREAL, shape=None, unit="mT",
                                 doc="Hall readings, background removed (N or 3N)")
    valid = Input[np.ndarray](IecType.BOOL, shape=None, default=True,
                              doc="Per-sensor validity (N); unwired means all valid")
    # Not named ``reset``: that is FunctionBlock.reset(), the runtime's cold start.
    reset_track = Input[bool](IecType.BOOL, doc="Rising edge forgets the track (cold start)")

    x_mm = Output[float](IecType.LREAL, unit="mm", doc="Magnet centre x (array frame)")
    y_mm = Output[float](IecType.LREAL, unit="mm", doc="Magnet centre y (array frame)")
    z_mm = Output[float](IecType.LREAL, unit="mm", doc="Magnet centre z (array frame)")
    theta_deg = Output[float](IecType.LREAL, unit="deg", doc="Axis polar angle from +z")
    phi_deg = Output[float](IecType.LREAL, unit="deg", doc="Axis azimuth from +x")
    residual_mT = Output[float](IecType.LREAL, unit="mT",
                                doc="Residual rms of the fit; -1 when no fit was made")
    iterations = Output[int](IecType.INT, doc="LM iterations this cycle")
    status = Output[int](IecType.INT, doc="EstimateStatus: 0 OK, 1 NOT_CONVERGED, 2 LOST")
    sigma_x_mm = Output[float](IecType.LREAL, unit="mm", doc="Standard deviation of x")
    sigma_y_mm = Output[float](IecType.LREAL, unit="mm", doc="Standard deviation of y")
    sigma_z_mm = Output[float](IecType.LREAL, unit="mm", doc="Standard deviation of z")
    moment_scale = Output[float](IecType.LREAL, doc="Fitted moment scale (1 unless fitted)")
    ok = Output[bool](IecType.BOOL, doc="Pose valid this cycle")
    searching = Output[bool](IecType.BOOL,
                             doc="A cold start is running (spread over cycles)")

    max_iterations = Param[int](IecType.INT, default=20, minimum=1, maximum=1000)
    noise_mT = Param[float](IecType.LREAL, default=0.01, minimum=1e-6, unit="mT")
    x_min_mm = Param[float](IecType.LREAL, default=-50.0, unit="mm")
    x_max_mm = Param[float](IecType.LREAL, default=50.0, unit="mm")
    y_min_mm = Param[float](IecType.LREAL, default=-50.0, unit="mm")
    y_max_mm = Param[float](IecType.LREAL, default=50.0, unit="mm")
    z_min_mm = Param[float](IecType.LREAL, default=20.0, unit="mm")
    z_max_mm = Param[float](IecType.LREAL, default=100.0, unit="mm")
    fit_scale = Param[bool](IecType.BOOL, default=False, doc="Also fit the moment scale")
    sensor_mode = Param[str](IecType.STRING, default="bz", doc="'bz' or 'xyz'",
                             choices=("bz", "xyz"))
    cold_start_interval_cycles = Param[int](
        IecType.INT, default=5, minimum=1, maximum=1000,
        doc="After a failed cold start, cycles to wait before the next one (a cold "
            "start costs several warm solves: retrying every cycle would overrun it)")
    cold_start_evaluations_per_cycle = Param[int](
        IecType.INT, default=8, minimum=1, maximum=32767,
        doc="Field-model calls a cold start may take per cycle (it goes on at the next "
            "cycle); the largest value runs it in one cycle")

    def setup(self) -> None:
        """Build the model, array and estimator from the parameters.

        Raises
        ------
        ValueError
            For an unknown model or sensor mode, an empty volume, or a wired
            ``field_mT`` / ``valid`` whose length does not match the array.
        """
        try:
            mode = SensorMode(str(self.sensor_mode).lower())
        except ValueError:
            raise ValueError(
                f"expected sensor_mode 'bz' or 'xyz', found {self.sensor_mode!r}") from None
        model = self.field_model()
        array = self.sensor_array(three_axis=mode is SensorMode.XYZ)
        volume = SensingVolume(self.x_min_mm, self.x_max_mm, self.y_min_mm, self.y_max_mm,
                               self.z_min_mm, self.z_max_mm)
        options = EstimatorOptions(max_iterations=int(self.max_iterations),
                                   fit_scale=bool(self.fit_scale),
                                   noise_mT=float(self.noise_mT), volume=volume)
        n, m = array.n_sensors, array.n_readings
        if np.ndim(self.field_mT) == 0:
            self.field_mT = np.zeros(m)
        elif np.shape(self.field_mT) != (m,):
            raise ValueError(
                f"field_mT: expected {m} readings for a {self.rows} x {self.cols} "
                f"{mode.value} array, found shape {np.shape(self.field_mT)}")
        if np.ndim(self.valid) == 0:
            self.valid = np.ones(n, dtype=bool)
        elif np.shape(self.valid) != (n,):
            raise ValueError(
                f"valid: expected {n} flags (one per sensor), found shape "
                f"{np.shape(self.valid)}")
        self._estimator = LmEstimator(model, array, options)
        self._estimator.cold_start()  # build the search grid now, not in a cycle
        self._tracker = PoseTracker(self._estimator)
        self._search: ColdSearch | None = None
        self._reset_prev = False
        self._was_lost = False
        self._next_cold_cycle = 0

    def estimator(self) -> LmEstimator:
        """The estimator built from this block's parameters (for offline use)."""
        return self._estimator

    def on_param_changed(self, key: str) -> None:
        """Rebuild the estimator; the track restarts with a cold start."""
        self.setup()

    def call(self, ctx: CycleContext) -> None:
        """Run one estimate, or one slice of a cold start."""
        if self.reset_track and not self._reset_prev:
            self._tracker.reset()
            self._search = None
        self._reset_prev = bool(self.reset_track)
        valid = np.asarray(self.valid, dtype=bool)
        if self.input_quality("field_mT") is Quality.BAD:
            valid = np.zeros_like(valid)
        if self._tracker.last_pose is None:
            result = self._cold_slice(ctx, valid)
            if result is None:
                return
        else:
            result = self._tracker.step(self.field_mT, valid)
        self._publish(ctx, result)

    def _cold_slice(self, ctx: CycleContext, valid: np.ndarray) -> EstimateResult | None:
        """One cycle of a cold start; the cycle's result once it has ended, else None
        (the outputs say that the search goes on, or that it waits to retry)."""
        if self._search is None:
            if ctx.cycle < self._next_cold_cycle:
                self._searching_outputs(searching=False)
                return None
            self._search = self._estimator.cold_search(self.field_mT, valid)
        found = self._search.advance(int(self.cold_start_evaluations_per_cycle))
        if found is None:
            self._searching_outputs(searching=True)
            return None
        self._search = None
        self.searching = False
        if found.status is EstimateStatus.LOST:
            if found.evaluations > 0:
                # Only a cold start that searched and failed waits: one refused at
                # once (no signal) costs nothing to repeat.
                self._next_cold_cycle = ctx.cycle + int(self.cold_start_interval_cycles)
            return found
        # The search ran on the sample of its first cycle: adopt what it found and
        # warm-solve this cycle's sample from it.
        self._tracker.adopt(found)
        return self._tracker.step(self.field_mT, valid)

    def _searching_outputs(self, searching: bool) -> None:
        self.status = int(EstimateStatus.LOST)
        self.iterations = 0
        self.ok = False
        self.searching = searching

    def _publish(self, ctx: CycleContext, result: EstimateResult) -> None:
        self.status = int(result.status)
        self.iterations = int(result.iterations)
        self.residual_mT = (float(result.residual_rms_mT)
                            if math.isfinite(result.residual_rms_mT) else -1.0)
        lost = result.status is EstimateStatus.LOST
        self.ok = result.status is EstimateStatus.OK
        if lost:
            if not self._was_lost:
                self.fault(ctx, "track_lost", f"magnet track lost: {result.message}",
                           Severity.WARNING)
        else:
            x, y, z = (float(v) for v in result.pose.position_mm)
            self.x_mm, self.y_mm, self.z_mm = x, y, z
            self.theta_deg = result.pose.theta_deg
            self.phi_deg = result.pose.phi_deg
            sx, sy, sz = (float(v) for v in result.sigma_mm)
            self.sigma_x_mm, self.sigma_y_mm, self.sigma_z_mm = sx, sy, sz
            self.moment_scale = float(result.scale)
        self._was_lost = lost
