"""The physics twin: magnet on a scenario, Hall array on the EE, cable robot, errors.

Per cycle the caller gives the time and the four winch positions (drive counts, as
the simulated drives report them); the twin finds the TRUE end-effector position
from them with the TRUE geometry (nominal plus the robot errors of the error model),
evaluates the exact cylinder field (magpylib) at the sensors, applies the Hall errors
and quantizes to the ADC's int16 counts, which the simulated Modbus module serves.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import forward_kinematics
from tools.twin.adc_quantizer import AdcQuantizer
from tools.twin.error_model import ErrorDraw, ErrorModel
from tools.twin.hall_array import HallArray
from tools.twin.magnet_field import CylinderBzField, CylinderMagnet, axis_from_angles
from tools.twin.scenarios import Scenario, ScenarioPlan, build_scenario


@dataclass(frozen=True)
class TruthSample:
    """Ground truth at one step.

    Attributes
    ----------
    t_s
        Time of the step, s.
    magnet_global_mm
        Magnet centre in the global frame, (3,) mm.
    axis
        Unit magnetization axis, (3,).
    theta_deg, phi_deg
        Axis angles (Eq. 4), deg.
    magnet_array_mm
        Magnet centre in the array frame (what the estimator should find), (3,) mm.
    ee_xy_mm
        True EE centre (array centre) in the global plane, (2,) mm.
    magnet_present
        False while the magnet is removed (baseline capture).
    bz_true_mT
        Exact magnet Bz at each sensor, no errors, (n,) mT (zeros when absent).
    """

    t_s: float
    magnet_global_mm: np.ndarray
    axis: np.ndarray
    theta_deg: float
    phi_deg: float
    magnet_array_mm: np.ndarray
    ee_xy_mm: np.ndarray
    magnet_present: bool
    bz_true_mT: np.ndarray


def true_geometry(nominal: CdprGeometry, draw: ErrorDraw) -> CdprGeometry:
    """The robot as built: nominal anchors plus their errors, drum radius scaled."""
    return dataclasses.replace(
        nominal,
        anchors_mm=nominal.anchors_mm + draw.anchor_error_mm,
        drum_radius_mm=nominal.drum_radius_mm * draw.drum_radius_scale,
    )


class PhysicsTwin:
    """Magnet + Hall array + cable robot, stepped explicitly by the caller.

    Parameters
    ----------
    geometry
        NOMINAL robot geometry (what the controller believes).
    magnet
        The capsule's magnet.
    array
        The Hall array (5 x 5, 8 mm by default).
    scenario
        A plan, a :class:`Scenario` or its name (built centred on the home position).
    error_model
        Magnitudes; ``None`` for the standard model.
    seed
        Seed of the error realization and of the noise.

    Raises
    ------
    ValueError
        For an unknown scenario name.
    """

    def __init__(
        self,
        geometry: CdprGeometry,
        magnet: CylinderMagnet | None = None,
        array: HallArray | None = None,
        scenario: ScenarioPlan | Scenario | str = Scenario.STATIC,
        error_model: ErrorModel | None = None,
        seed: int = 0,
    ) -> None:
        self.nominal_geometry = geometry
        self.magnet = magnet or CylinderMagnet()
        self.array = array or HallArray()
        if not isinstance(scenario, ScenarioPlan):
            scenario = build_scenario(scenario, centre_xy_mm=geometry.home_xy_mm)
        self.scenario = scenario
        self.error_model = error_model or ErrorModel.standard()
        self.errors = self.error_model.draw(seed, self.array.n_sensors)
        self.true_geometry = true_geometry(geometry, self.errors)
        self.quantizer = AdcQuantizer(self.error_model.adc_full_scale_mT,
                                      self.error_model.adc_full_scale_counts)
        self.sensors_mm = self.array.positions_mm()
        self._field = CylinderBzField(self.magnet, self.sensors_mm)
        n = self.array.n_sensors
        self._bz = np.zeros(n)
        self._measured = np.zeros(n)
        self._counts = np.zeros(n, dtype=np.int16)
        self._last_winch: np.ndarray | None = None
        self._ee_xy = np.array(geometry.home_xy_mm, dtype=np.float64)
        self._magnet_present = True
        self._truth: TruthSample | None = None
        self.step(0.0, np.zeros(4))

    def set_magnet_present(self, present: bool) -> None:
        """Remove (False) or put back (True) the magnet; applies from the next step."""
        self._magnet_present = bool(present)

    def ee_xy_from_counts(self, winch_counts: npt.ArrayLike) -> np.ndarray:
        """True EE centre (2,) mm for drive positions (4,) counts, via the true geometry.

        Raises
        ------
        ValueError
            When ``winch_counts`` is not of shape (4,) or not finite.
        """
        counts = np.asarray(winch_counts, dtype=np.float64)
        if counts.shape != (4,):
            raise ValueError(f"winch_counts: expected shape (4,), found {counts.shape}")
        if not np.all(np.isfinite(counts)):
            raise ValueError(f"winch_counts: expected finite numbers, found {counts.tolist()}")
        lengths = self.true_geometry.counts_to_lengths(counts)
        return np.asarray(forward_kinematics(self.true_geometry, lengths), dtype=np.float64)

    def step(self, t_s: float, winch_counts: npt.ArrayLike) -> TruthSample:
        """Advance to time ``t_s`` with the drives at ``winch_counts``.

        Parameters
        ----------
        t_s
            Scenario time, s (clamped to the scenario's duration).
        winch_counts
            Drive positions relative to homing, shape (4,), counts.

        Returns
        -------
        TruthSample
            Also kept for :meth:`truth`; the counts for :meth:`adc_counts`.
        """
        counts = np.asarray(winch_counts, dtype=np.float64)
        # The EE is still most of the time (fixed scenarios, tracking deadband):
        # skip the forward kinematics when the drives did not move.
        if self._last_winch is None or not np.array_equal(counts, self._last_winch):
            self._ee_xy = self.ee_xy_from_counts(counts)
            self._last_winch = counts.copy()
        pose = self.scenario.pose_at(float(t_s))
        magnet_array = pose.position_mm.copy()
        magnet_array[0:2] -= self._ee_xy
        if self._magnet_present:
            self._field.bz_mT(magnet_array, pose.theta_deg, pose.phi_deg, out=self._bz)
        else:
            self._bz[...] = 0.0
        self.errors.measured_mT(self._bz, self._measured)
        self.quantizer.to_counts(self._measured, out=self._counts)
        self._truth = TruthSample(
            t_s=float(t_s),
            magnet_global_mm=pose.position_mm,
            axis=axis_from_angles(pose.theta_deg, pose.phi_deg),
            theta_deg=pose.theta_deg,
            phi_deg=pose.phi_deg,
            magnet_array_mm=magnet_array,
            ee_xy_mm=self._ee_xy.copy(),
            magnet_present=self._magnet_present,
            bz_true_mT=self._bz.copy(),
        )
        return self._truth

    def adc_counts(self) -> np.ndarray:
        """ADC counts of the last step, int16 (n,), channel hesNN at index NN."""
        return self._counts.copy()

    def truth(self) -> TruthSample:
        """Ground truth of the last step."""
        assert self._truth is not None
        return self._truth

    def baseline_counts(self) -> np.ndarray:
        """One fresh sample with the magnet absent (offsets, Earth field, noise), int16 (n,).

        Does not change the state of the last step.
        """
        measured = np.zeros(self.array.n_sensors)
        self.errors.measured_mT(np.zeros(self.array.n_sensors), measured)
        return self.quantizer.to_counts(measured)

    def background_mT(self) -> np.ndarray:
        """Exact background each sensor reads without the magnet, no noise, (n,) mT."""
        m = self.error_model
        return np.asarray(m.earth_bz_mT * self.errors.hall_gain + self.errors.hall_offset_mT)
