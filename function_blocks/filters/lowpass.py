"""Low-pass filter block: first-order or Butterworth, per channel, designed by scipy."""

from __future__ import annotations

from enum import Enum

import numpy as np

from function_blocks.filters.sos_bank import SosBank
from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType


class FilterKind(Enum):
    """Filter family chosen by the ``kind`` parameter."""

    FIRST_ORDER = "first_order"
    """One pole (bilinear transform, prewarped: exactly -3 dB at the cutoff)."""
    BUTTERWORTH = "butterworth"
    """Maximally flat, ``order`` poles."""


def parse_kind(text: str) -> FilterKind:
    """The :class:`FilterKind` named by ``text``.

    Raises
    ------
    ValueError
        Naming the allowed kinds and what was found.
    """
    try:
        return FilterKind(text)
    except ValueError:
        allowed = ", ".join(repr(k.value) for k in FilterKind)
        raise ValueError(f"kind: expected one of {allowed}, found {text!r}") from None


def design_sos(kind: FilterKind, cutoff_hz: float, order: int, sample_rate_hz: float
               ) -> np.ndarray:
    """Second-order sections of a digital low-pass filter.

    Parameters
    ----------
    kind
        Filter family.
    cutoff_hz
        -3 dB frequency (Hz), below the Nyquist frequency.
    order
        Butterworth order (ignored for first order).
    sample_rate_hz
        Sampling rate (Hz), 1 / task interval.

    Returns
    -------
    np.ndarray
        Shape (n_sections, 6).

    Raises
    ------
    ValueError
        When the cutoff is not in (0, sample_rate_hz / 2).
    """
    nyquist_hz = 0.5 * sample_rate_hz
    if not 0.0 < cutoff_hz < nyquist_hz:
        raise ValueError(
            f"cutoff_hz: expected 0 < cutoff < {nyquist_hz:g} Hz (Nyquist at "
            f"{sample_rate_hz:g} Hz sampling), found {cutoff_hz:g}"
        )
    n = 1 if kind is FilterKind.FIRST_ORDER else int(order)
    # Imported here: scipy.signal takes about a second to import, which every ``plc``
    # command that only builds a project (validate, a tool) would otherwise pay.
    from scipy import signal

    sos = signal.butter(n, cutoff_hz, btype="low", output="sos", fs=sample_rate_hz)
    return np.asarray(sos, dtype=np.float64)


class LowPass(FunctionBlock):
    """Per-channel low-pass filter of an LREAL array.

    Designed lazily at the first call (sample rate ``1 / ctx.dt_s``) and again when the
    task interval, ``kind``, ``cutoff_hz`` or ``order`` change; a redesign restarts each
    channel in steady state at its last output, so the output stays continuous. The
    first valid sample of a channel sets its state to steady state: no start transient.

    Inputs
    ------
    x : LREAL (n,)
        Signal.
    valid : BOOL (n,)
        False (or a non-finite ``x``) holds that channel's output and state. Unwired:
        all valid.

    Outputs
    -------
    y : LREAL (n,)
        Filtered signal.

    Faults
    ------
    ``lowpass_design`` ERROR once when the cutoff is not below Nyquist at the task's
    sample rate; the block then passes ``x`` through.
    """

    x = Input[np.ndarray](IecType.LREAL, shape=None, doc="signal")
    valid = Input[np.ndarray](IecType.BOOL, shape=None, default=True,
                              doc="channel valid; invalid holds the output")
    y = Output[np.ndarray](IecType.LREAL, shape=None, doc="filtered signal")

    kind = Param[str](IecType.STRING, default="butterworth",
                      doc="'first_order' or 'butterworth'",
                      choices=tuple(k.value for k in FilterKind))
    cutoff_hz = Param[float](IecType.LREAL, default=5.0, minimum=1e-6, unit="Hz",
                             doc="-3 dB frequency")
    order = Param[int](IecType.INT, default=2, minimum=1, maximum=10,
                       doc="Butterworth order")

    def setup(self) -> None:
        """Check the parameters and forget any previous design and state."""
        self._kind = parse_kind(str(self.kind))
        self._bank: SosBank | None = None
        self._design_key: tuple[FilterKind, float, int, float] | None = None
        self._design_failed = False
        self._n: int | None = None
        self._fs_hz: float | None = None

    def _allocate(self, n: int) -> None:
        self._n = n
        self._initialized = np.zeros(n, dtype=bool)
        self._mask = np.zeros(n, dtype=bool)
        self._x = np.zeros(n)
        y = self.__dict__.get("y")
        self._y_port_is_array = isinstance(y, np.ndarray)
        self._y = y if isinstance(y, np.ndarray) and y.shape == (n,) else np.zeros(n)
        self._bank = None
        self._design_key = None

    def on_param_changed(self, key: str) -> None:
        """Check and apply a new kind, cutoff or order (e.g. written from the HMI).

        Raises
        ------
        ValueError
            When the new value makes an impossible filter at the current sample rate;
            the previous value is kept.
        """
        if key not in ("kind", "cutoff_hz", "order"):
            return
        previous = self._design_key
        try:
            kind = parse_kind(str(self.kind))
            fs_hz = self._fs_hz
            if fs_hz is None and self.task_interval_s:
                fs_hz = 1.0 / self.task_interval_s  # not called yet: the task's rate
            if fs_hz is not None:
                design_sos(kind, float(self.cutoff_hz), int(self.order), fs_hz)
        except ValueError:
            if previous is not None:
                self.kind = previous[0].value
                self.cutoff_hz = previous[1]
                self.order = previous[2]
            raise
        self._kind = kind
        self._design_failed = False

    def _redesign(self, ctx: CycleContext, key: tuple[FilterKind, float, int, float]) -> None:
        assert self._n is not None
        try:
            sos = design_sos(key[0], key[1], key[2], key[3])
        except ValueError as err:
            self._bank = None
            self._design_key = key
            if not self._design_failed:
                self._design_failed = True
                self.fault(ctx, "lowpass_design", f"{err}; passing the signal through",
                           Severity.ERROR)
            return
        bank = SosBank(sos, self._n)
        if self._initialized.any():
            bank.init_steady(self._y, where=self._initialized)
        self._bank = bank
        self._design_key = key
        self._design_failed = False

    def call(self, ctx: CycleContext) -> None:
        """Filter one sample of every channel."""
        x_in = self.x
        if not isinstance(x_in, np.ndarray) or x_in.ndim != 1:
            x_in = np.atleast_1d(np.asarray(x_in, dtype=np.float64)).ravel()
        if self._n is None or x_in.shape != (self._n,):
            self._allocate(int(x_in.size))
        fs_hz = 1.0 / float(ctx.dt_s)
        self._fs_hz = fs_hz
        key = (self._kind, float(self.cutoff_hz), int(self.order), fs_hz)
        if key != self._design_key:
            self._redesign(ctx, key)

        np.copyto(self._x, x_in, casting="unsafe")
        mask = self._mask
        np.isfinite(self._x, out=mask)
        mask &= self.valid  # a scalar True when unwired; broadcasts

        bank = self._bank
        if bank is None:
            np.copyto(self._y, self._x, where=mask)
        else:
            fresh = mask & ~self._initialized
            if fresh.any():
                bank.init_steady(self._x, where=fresh)
                self._initialized |= fresh
            bank.step(self._x, self._y, where=None if mask.all() else mask)
        if self._y_port_is_array:
            if self._y is not self.y:
                np.copyto(self.y, self._y)
        else:
            self.y = float(self._y[0]) if self._n == 1 else self._y.copy()  # type: ignore[assignment]
