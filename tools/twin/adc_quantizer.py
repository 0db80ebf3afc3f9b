"""The ADC of the Hall module: field (mT) to signed, saturating integer counts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AdcQuantizer:
    """Linear ADC: ``counts = round(field_mT / full_scale_mT * full_scale_counts)``.

    Counts saturate at the limits of the output type (int16: -32768 .. 32767), as a
    real converter clips beyond its input range.

    Attributes
    ----------
    full_scale_mT
        Field at ``full_scale_counts``, mT.
    full_scale_counts
        Counts at ``full_scale_mT``.
    """

    full_scale_mT: float = 40.0
    full_scale_counts: int = 32767

    @property
    def mT_per_count(self) -> float:
        """Resolution, mT per count."""
        return self.full_scale_mT / self.full_scale_counts

    def to_counts(self, field_mT: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Quantize and saturate.

        Parameters
        ----------
        field_mT
            Shape (n,), mT (non-finite values saturate, NaN reads as 0).
        out
            Optional int16 output, shape (n,).

        Returns
        -------
        np.ndarray
            int16, shape (n,).
        """
        scaled = np.rint(np.nan_to_num(np.asarray(field_mT, dtype=np.float64) / self.mT_per_count))
        np.clip(scaled, -32768, 32767, out=scaled)
        if out is None:
            return scaled.astype(np.int16)
        np.copyto(out, scaled, casting="unsafe")
        return out

    def to_field_mT(self, counts: np.ndarray) -> np.ndarray:
        """Counts back to mT, shape (n,)."""
        return np.asarray(counts, dtype=np.float64) * self.mT_per_count
