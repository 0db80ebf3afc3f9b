"""Fixed-length delay line of small vectors, for pairing samples of different ages."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class DelayLine:
    """Returns each pushed vector again ``delay_cycles`` pushes later.

    Parameters
    ----------
    delay_cycles
        Delay in pushes (>= 0; 0 returns the value just pushed).
    width
        Length of each vector.

    Raises
    ------
    ValueError
        When ``delay_cycles`` is negative or ``width`` is not positive.
    """

    def __init__(self, delay_cycles: int, width: int) -> None:
        if delay_cycles < 0:
            raise ValueError(f"delay_cycles: expected >= 0, found {delay_cycles}")
        if width < 1:
            raise ValueError(f"width: expected >= 1, found {width}")
        self.delay_cycles = int(delay_cycles)
        self._ring = np.zeros((self.delay_cycles + 1, width))
        self._index = 0
        self._primed = False

    def fill(self, value: npt.ArrayLike) -> None:
        """Set every slot to ``value`` ((width,)), as if it had been pushed forever."""
        self._ring[:] = value
        self._primed = True

    def push(self, value: npt.ArrayLike) -> FloatArray:
        """Store ``value`` ((width,)) and return the one pushed ``delay_cycles`` ago.

        Before the line is full, the oldest value pushed so far comes out (the first
        push primes every slot).

        Returns
        -------
        numpy.ndarray
            (width,) view into the line, valid until the next push.
        """
        if not self._primed:
            self.fill(value)
        n = len(self._ring)
        self._ring[self._index] = value
        self._index = (self._index + 1) % n
        out: FloatArray = self._ring[self._index]
        return out
