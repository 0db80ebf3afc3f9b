"""A bank of identical second-order-section IIR filters, one per channel, in numpy.

Direct form II transposed, the same recursion as ``scipy.signal.sosfilt``, per section
``s`` with input ``u`` and output ``y``::

    y      = b0 u + z0
    z0'    = b1 u - a1 y + z1
    z1'    = b2 u - a2 y

vectorized over the channel axis on preallocated arrays, so that one step of 25
channels costs a few numpy calls per section and allocates nothing.
"""

from __future__ import annotations

import numpy as np


class SosBank:
    """Second-order sections applied to n channels in parallel.

    Parameters
    ----------
    sos
        Sections, shape (n_sections, 6): ``b0 b1 b2 a0 a1 a2`` (as from scipy.signal).
    n_channels
        Number of independent channels.

    Raises
    ------
    ValueError
        For a badly shaped ``sos`` or a section with ``a0 == 0``.
    """

    def __init__(self, sos: np.ndarray, n_channels: int) -> None:
        sos = np.asarray(sos, dtype=np.float64)
        if sos.ndim != 2 or sos.shape[1] != 6 or sos.shape[0] < 1:
            raise ValueError(f"expected sos of shape (n_sections, 6), found {sos.shape}")
        if np.any(sos[:, 3] == 0.0):
            raise ValueError("expected a0 != 0 in every section")
        self.sos = sos / sos[:, 3:4]
        self.n_sections = int(sos.shape[0])
        self.n_channels = int(n_channels)
        self._coef = [tuple(float(c) for c in row) for row in self.sos]
        # Per-section DC gain, used to start each section in steady state.
        self.section_dc_gain = self.sos[:, 0:3].sum(axis=1) / self.sos[:, 3:6].sum(axis=1)
        shape = (self.n_sections, 2, self.n_channels)
        self.state = np.zeros(shape)
        self._next = np.zeros(shape)
        self._y = np.zeros((self.n_sections, self.n_channels))
        self._tmp = np.zeros(self.n_channels)

    def init_steady(self, x0: np.ndarray, where: np.ndarray | None = None) -> None:
        """Set the state to the steady state of a constant input ``x0`` (n,).

        Parameters
        ----------
        x0
            Constant input per channel, shape (n,).
        where
            Channels to initialize, BOOL (n,); all when ``None``.
        """
        u = np.array(x0, dtype=np.float64)
        z = np.zeros_like(self.state)
        for s, (b0, _b1, b2, _a0, _a1, a2) in enumerate(self._coef):
            g = float(self.section_dc_gain[s])
            z[s, 1] = (b2 - a2 * g) * u
            z[s, 0] = (g - b0) * u
            u = g * u
        if where is None:
            self.state[...] = z
        else:
            np.copyto(self.state, z, where=where)

    def step(self, x: np.ndarray, y_out: np.ndarray, where: np.ndarray | None = None) -> None:
        """Filter one sample per channel.

        Parameters
        ----------
        x
            Input, shape (n,).
        y_out
            Output, shape (n,), written in place (only at ``where``).
        where
            Channels to advance, BOOL (n,); the others keep their state and output.
        """
        nxt = self._next
        tmp = self._tmp
        u = x
        for s, (b0, b1, b2, _a0, a1, a2) in enumerate(self._coef):
            ys = self._y[s]
            z0 = self.state[s, 0]
            z1 = self.state[s, 1]
            np.multiply(u, b0, out=ys)
            ys += z0
            n0 = nxt[s, 0]
            np.multiply(u, b1, out=n0)
            np.multiply(ys, a1, out=tmp)
            n0 -= tmp
            n0 += z1
            n1 = nxt[s, 1]
            np.multiply(u, b2, out=n1)
            np.multiply(ys, a2, out=tmp)
            n1 -= tmp
            u = ys
        if where is None:
            self.state, self._next = nxt, self.state
            np.copyto(y_out, u)
        else:
            np.copyto(self.state, nxt, where=where)
            np.copyto(y_out, u, where=where)
