"""Settings of the Levenberg-Marquardt pose estimator."""

from __future__ import annotations

from dataclasses import dataclass, field

from function_blocks.magnetics.sensing_volume import SensingVolume


@dataclass(frozen=True)
class EstimatorOptions:
    """Tuning of :class:`LmEstimator`.

    Attributes
    ----------
    max_iterations
        Iteration cap of a warm-started solve.
    cold_max_iterations
        Iteration cap of each candidate refinement in a cold start.
    fit_scale
        Also fit a moment scale (6th parameter), for a magnet of unknown strength.
    noise_mT
        Sensor noise (mT rms) for the covariance and the LOST test; ``None`` takes
        sigma from the residual for the covariance and 0.01 mT for the LOST test.
    lost_noise_factor
        LOST when the residual rms exceeds ``lost_noise_factor * noise +
        lost_relative * rms(measured)``.
    lost_relative
        Relative part of the LOST threshold: covers gain errors and model mismatch
        (the dipole is off by a few percent at 40 mm).
    min_signal_factor
        LOST when rms(measured) is below this many noise levels (no magnet).
    volume
        Admissible magnet centres; a pose outside is LOST, and the cold start
        searches this box.
    volume_margin_mm
        Tolerance around ``volume`` before a pose counts as outside.
    step_tol_mm, step_tol_rad
        Converged when a step moves less than both.
    cost_rel_tol
        Converged when an accepted step lowers the cost by less than this fraction.
    cost_tol_noise
        Converged when an accepted step lowers the cost (mT^2) by less than this many
        noise variances: the pose is then within ~sqrt(cost_tol_noise) standard
        deviations of the optimum.
    damping_init
        Initial Marquardt damping, relative to ``diag(J^T J)`` (dimensionless).
    cold_grid_step_mm
        Spacing of the cold-start candidate grid (mm).
    cold_candidates
        Best grid candidates refined by LM in a cold start.
    """

    max_iterations: int = 20
    cold_max_iterations: int = 60
    fit_scale: bool = False
    noise_mT: float | None = 0.01
    lost_noise_factor: float = 10.0
    lost_relative: float = 0.1
    min_signal_factor: float = 5.0
    volume: SensingVolume = field(default_factory=SensingVolume)
    volume_margin_mm: float = 0.0
    step_tol_mm: float = 1e-3
    step_tol_rad: float = 1e-5
    cost_rel_tol: float = 1e-10
    cost_tol_noise: float = 0.01
    damping_init: float = 1e-5
    cold_grid_step_mm: float = 10.0
    cold_candidates: int = 3

    def __post_init__(self) -> None:
        if self.max_iterations < 1 or self.cold_max_iterations < 1:
            raise ValueError(
                f"expected iteration caps >= 1, found {self.max_iterations}, "
                f"{self.cold_max_iterations}")
        if self.noise_mT is not None and not self.noise_mT > 0.0:
            raise ValueError(f"expected noise_mT > 0 or None, found {self.noise_mT}")
        if self.cold_candidates < 1:
            raise ValueError(f"expected cold_candidates >= 1, found {self.cold_candidates}")

    @property
    def noise_floor_mT(self) -> float:
        """Noise level used by the LOST and no-signal tests (mT)."""
        return self.noise_mT if self.noise_mT is not None else 0.01
