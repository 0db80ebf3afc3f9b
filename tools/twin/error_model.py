"""The standard error model of the twin, seeded and overridable (README, "Simulation and
its error model").

A model is a frozen set of magnitudes; :meth:`ErrorModel.draw` turns it and a seed into
one realization (per-sensor offsets and gains, robot geometry errors). The per-sample
Hall noise comes from a separate random stream, so the same seed gives the same
sensor and robot errors whatever the number of samples taken.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class ErrorModel:
    """Magnitudes of every simulated error.

    Attributes
    ----------
    hall_noise_mT
        White noise, rms per sensor per sample, mT.
    hall_offset_mT
        Per-sensor offset, uniform in +- this, mT.
    earth_bz_mT
        Background Bz common to all sensors (Earth field), mT.
    hall_gain_rel
        Per-sensor gain error, uniform in +- this (0.005 = 0.5 %).
    adc_full_scale_mT, adc_full_scale_counts
        The ADC: full_scale_counts at full_scale_mT, int16 saturating.
    anchor_sigma_mm
        Anchor point error, N(0, sigma) per coordinate, mm.
    drum_radius_rel
        Relative drum radius error (0.001 = +0.1 %), the same on every winch.
    """

    hall_noise_mT: float = 0.010
    hall_offset_mT: float = 0.05
    earth_bz_mT: float = -0.045
    hall_gain_rel: float = 0.005
    adc_full_scale_mT: float = 40.0
    adc_full_scale_counts: int = 32767
    anchor_sigma_mm: float = 0.3
    drum_radius_rel: float = 0.001

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not np.isfinite(value):
                raise ValueError(f"{f.name}: expected a finite number, found {value!r}")
        for name in ("hall_noise_mT", "hall_offset_mT", "hall_gain_rel", "anchor_sigma_mm"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: expected >= 0, found {getattr(self, name)}")
        if self.adc_full_scale_mT <= 0 or self.adc_full_scale_counts < 1:
            raise ValueError(
                "expected adc_full_scale_mT > 0 and adc_full_scale_counts >= 1, found "
                f"{self.adc_full_scale_mT}, {self.adc_full_scale_counts}"
            )

    @classmethod
    def standard(cls, **overrides: Any) -> ErrorModel:
        """The standard model (README, "Simulation and its error model"), with optional overrides.

        Raises
        ------
        TypeError
            For an unknown field name.
        """
        return dataclasses.replace(cls(), **overrides)

    @classmethod
    def none(cls, **overrides: Any) -> ErrorModel:
        """No noise, offset, gain or robot error; only the ADC quantization remains."""
        base = cls(hall_noise_mT=0.0, hall_offset_mT=0.0, earth_bz_mT=0.0, hall_gain_rel=0.0,
                   anchor_sigma_mm=0.0, drum_radius_rel=0.0)
        return dataclasses.replace(base, **overrides)

    @classmethod
    def named(cls, name: str, **overrides: Any) -> ErrorModel:
        """``"standard"`` or ``"none"``.

        Raises
        ------
        ValueError
            For another name.
        """
        if name == "standard":
            return cls.standard(**overrides)
        if name == "none":
            return cls.none(**overrides)
        raise ValueError(f"error model: expected 'standard' or 'none', found {name!r}")

    def draw(self, seed: int, n_sensors: int, n_anchors: int = 4) -> ErrorDraw:
        """One realization of the static errors, plus the noise stream.

        Parameters
        ----------
        seed
            Any non-negative integer; the same seed gives the same draw.
        n_sensors
            Hall channels.
        n_anchors
            Cable anchors.
        """
        static_ss, noise_ss = np.random.SeedSequence(seed).spawn(2)
        rng = np.random.default_rng(static_ss)
        offsets = rng.uniform(-1.0, 1.0, n_sensors) * self.hall_offset_mT
        gains = 1.0 + rng.uniform(-1.0, 1.0, n_sensors) * self.hall_gain_rel
        anchor_err = rng.standard_normal((n_anchors, 2)) * self.anchor_sigma_mm
        return ErrorDraw(
            model=self,
            hall_offset_mT=offsets,
            hall_gain=gains,
            anchor_error_mm=anchor_err,
            drum_radius_scale=1.0 + self.drum_radius_rel,
            noise_rng=np.random.default_rng(noise_ss),
        )


@dataclass
class ErrorDraw:
    """One realization of an :class:`ErrorModel`.

    Attributes
    ----------
    model
        The magnitudes it was drawn from.
    hall_offset_mT
        Shape (n,), mT.
    hall_gain
        Shape (n,), dimensionless (1 = exact).
    anchor_error_mm
        Shape (4, 2), mm, added to the nominal anchors.
    drum_radius_scale
        True drum radius / nominal.
    noise_rng
        Stream of the per-sample Hall noise.
    """

    model: ErrorModel
    hall_offset_mT: np.ndarray
    hall_gain: np.ndarray
    anchor_error_mm: np.ndarray
    drum_radius_scale: float
    noise_rng: np.random.Generator

    def measured_mT(self, bz_mT: np.ndarray, out: np.ndarray) -> np.ndarray:
        """What the sensors read for a true field: ``gain * (Bz + earth) + offset + noise``.

        Parameters
        ----------
        bz_mT
            True Bz of the magnet at each sensor, shape (n,), mT.
        out
            Output, shape (n,), mT; written in place and returned.
        """
        m = self.model
        if m.hall_noise_mT > 0.0:
            self.noise_rng.standard_normal(out=out)
            out *= m.hall_noise_mT
        else:
            out[...] = 0.0
        out += (bz_mT + m.earth_bz_mT) * self.hall_gain
        out += self.hall_offset_mT
        return out
