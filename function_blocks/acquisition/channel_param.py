"""A per-channel parameter: one number for every channel, or a scalar for all of them."""

from __future__ import annotations

from typing import Any

import numpy as np

from runtime.function_block import Param
from runtime.iec_types import IecType

ChannelValue = np.ndarray | float | None


class ChannelParam(Param[ChannelValue]):
    """A parameter whose length follows the block's channel count.

    The channel count is only known once the block is wired, so the declaration has
    no shape: a scalar applies to every channel and a sequence gives one value per
    channel (its length is checked by the block against the wired variable).
    ``None`` (allowed only as the default) means "not given".

    Parameters
    ----------
    default
        Scalar default for every channel, or ``None``.
    unit, doc
        As for :class:`runtime.function_block.Param`.
    """

    def __init__(self, default: float | None, *, unit: str = "", doc: str = "") -> None:
        super().__init__(IecType.LREAL, shape=None, default=default, unit=unit, doc=doc)

    def initial_value(self, shape: tuple[int, ...] | None = None) -> Any:
        """The default as given (a float or ``None``); broadcast by the block."""
        return self.default

    def check(self, value: Any) -> Any:
        """Accept a finite number or a 1-D sequence of finite numbers.

        Returns
        -------
        float or np.ndarray
            A float, or a float64 array of shape (n,).

        Raises
        ------
        ValueError
            Naming what was found.
        """
        if isinstance(value, bool):
            raise ValueError(f"expected a number or a list of numbers, found {value!r}")
        if isinstance(value, (int, float, np.integer, np.floating)):
            v = float(value)
            if not np.isfinite(v):
                raise ValueError(f"expected a finite number, found {value!r}")
            return v
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"expected a number or a list of numbers, found {value!r}"
            ) from None
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"expected a 1-D list of numbers, found shape {arr.shape}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"expected finite numbers, found {arr[bad[0]]} at index {bad[0]}")
        return arr.copy()


def broadcast_channels(value: ChannelValue, n: int, name: str, fill: float) -> np.ndarray:
    """Expand a per-channel parameter to shape (n,).

    Parameters
    ----------
    value
        Scalar, array (n,) or ``None`` (``fill`` everywhere).
    n
        Channel count.
    name
        Parameter name, for the error message.
    fill
        Value used when ``value`` is ``None``.

    Raises
    ------
    ValueError
        When an array does not have n elements.
    """
    if value is None:
        return np.full(n, fill, dtype=np.float64)
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.full(n, float(arr), dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), found {arr.shape}")
    return arr.astype(np.float64, copy=True)
