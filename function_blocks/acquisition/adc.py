"""ADC counts to a calibrated Hall field (mT) with per-channel validity and a baseline.

``field_mT = gain * (counts * full_scale_mT / full_scale_counts - offset_mT) - baseline``

``gain`` and ``offset_mT`` are the per-channel calibration (``plc calibrate`` writes
them; ``calibration_enabled: false`` sets them aside, for comparison).

A channel is invalid when its count is within ``saturation_margin_counts`` of full
scale (saturated), beyond full scale (out of range: a wrong register map or data type)
or not finite. Invalid channels keep their last valid field value and are flagged in
``valid`` so the estimator leaves them out.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from function_blocks.acquisition.calibration import channel_name
from function_blocks.acquisition.channel_param import ChannelParam, broadcast_channels
from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType
from runtime.process_image import Quality

_CHANNEL_PARAMS = ("gain", "offset_mT", "baseline_mT")


def _names(indices: np.ndarray, limit: int = 8) -> str:
    names = [channel_name(int(i)) for i in indices[:limit]]
    return ", ".join(names) + (" ..." if indices.size > limit else "")


class AdcToField(FunctionBlock):
    """Raw ADC counts of n Hall sensors to Bz in mT, calibrated and baseline-free.

    Inputs
    ------
    counts : DINT (n,)
        Raw counts, channel ``hesNN`` at index NN (the Modbus driver's ``<dev>.counts``).
    capture_baseline : BOOL
        Rising edge: average the next ``baseline_samples`` good cycles of the calibrated
        field (magnet absent) and use it as the new baseline.

    Outputs
    -------
    field_mT : LREAL (n,)
        Calibrated field minus baseline (mT); invalid channels hold their last value.
    valid : BOOL (n,)
        False for saturated, out-of-range or non-finite channels, or all channels when
        the input is BAD.
    bad_channels : INT
        Count of invalid channels.
    baseline_in_use_mT : LREAL (n,)
        The baseline currently subtracted (the ``baseline_mT`` parameter or the last
        capture); what ``plc baseline`` saves.
    baseline_busy, baseline_ready : BOOL
        Capture running; a baseline (loaded or captured) is in use.
    input_stale : BOOL
        The counts are STALE: outputs held from the last good cycle.
    ok : BOOL
        Input not BAD and ``bad_channels <= max_bad_channels``.
    calibration_active : BOOL
        A per-channel calibration (gain or offset not neutral) is being applied.
    calibration_info : STRING
        What is applied: ``"FILE, made CREATED_UTC"``, ``"off"`` or ``"none"``.
    calibration_age_s : LREAL
        Age of the calibration now (s): ``calibration_age_at_start_s`` plus the PLC
        clock; -1 when unknown. The tools layer sets the parameter from the file's
        date at start (a block never reads the wall clock).

    Faults (each once per event, re-armed when the condition clears)
    ------
    ``adc_input_bad`` ERROR, ``adc_too_many_bad`` ERROR, ``adc_channel_invalid``
    WARNING (newly invalid channels), ``adc_config`` ERROR (per-channel parameter of the
    wrong length), ``adc_baseline_incomplete`` WARNING.
    """

    counts = Input[np.ndarray](IecType.DINT, shape=None, doc="raw ADC counts")
    capture_baseline = Input[bool](IecType.BOOL, doc="rising edge starts a baseline capture")

    field_mT = Output[np.ndarray](IecType.LREAL, shape=None, unit="mT",
                                  doc="calibrated Bz, baseline removed")
    valid = Output[np.ndarray](IecType.BOOL, shape=None, doc="channel usable")
    bad_channels = Output[int](IecType.INT, doc="number of invalid channels")
    baseline_in_use_mT = Output[np.ndarray](IecType.LREAL, shape=None, unit="mT",
                                            doc="baseline being subtracted")
    baseline_busy = Output[bool](IecType.BOOL, doc="baseline capture running")
    baseline_ready = Output[bool](IecType.BOOL, doc="a baseline is in use")
    input_stale = Output[bool](IecType.BOOL, doc="counts stale, outputs held")
    ok = Output[bool](IecType.BOOL, doc="input good and few enough bad channels")
    calibration_active = Output[bool](IecType.BOOL, doc="a per-channel calibration applies")
    calibration_info = Output[str](IecType.STRING, doc="calibration in use and its date")
    calibration_age_s = Output[float](IecType.LREAL, unit="s",
                                      doc="age of the calibration, -1 when unknown")

    full_scale_mT = Param[float](IecType.LREAL, default=40.0, minimum=1e-9, unit="mT",
                                 doc="field at full_scale_counts")
    full_scale_counts = Param[int](IecType.DINT, default=32767, minimum=1,
                                   doc="counts at full_scale_mT")
    gain = ChannelParam(1.0, doc="per-channel gain correction")
    offset_mT = ChannelParam(0.0, unit="mT", doc="per-channel zero offset")
    baseline_mT = ChannelParam(None, unit="mT", doc="saved baseline (magnet absent)")
    calibration_enabled = Param[bool](IecType.BOOL, default=True,
                                      doc="apply gain and offset_mT (false: raw sensors)")
    calibration_source = Param[str](IecType.STRING, default="",
                                    doc="file the calibration came from")
    calibration_created_utc = Param[str](IecType.STRING, default="",
                                         doc="when the calibration was made (ISO 8601)")
    calibration_age_at_start_s = Param[float](IecType.LREAL, default=-1.0, minimum=-1.0,
                                              unit="s", doc="age when the PLC started")
    baseline_samples = Param[int](IecType.INT, default=100, minimum=1,
                                  doc="cycles averaged by a capture")
    saturation_margin_counts = Param[int](IecType.DINT, default=8, minimum=0,
                                          doc="counts this close to full scale are saturated")
    max_bad_channels = Param[int](IecType.INT, default=3, minimum=0,
                                  doc="more invalid channels than this is an ERROR")

    def setup(self) -> None:
        """Allocate per-channel state when the channel count is known (wired shape)."""
        self._n: int | None = None
        self._config_error: str | None = None
        self._prev_capture = False
        self._bad_latched = False
        self._too_many_latched = False
        self._config_latched = False
        self._capture_left = 0
        self._accepted: dict[str, Any] = {k: self.__dict__[k] for k in _CHANNEL_PARAMS}
        if isinstance(self.counts, np.ndarray) and self.counts.ndim == 1:
            self._allocate(int(self.counts.shape[0]))
            if self._config_error is not None:
                raise ValueError(self._config_error)

    def _allocate(self, n: int) -> None:
        self._n = n
        self._raw = np.zeros(n)
        self._work = np.zeros(n)
        self._valid_now = np.zeros(n, dtype=bool)
        self._prev_valid = np.ones(n, dtype=bool)
        self._sum = np.zeros(n)
        self._count = np.zeros(n, dtype=np.int64)
        self.field_mT = self._own_array("field_mT", n, np.float64)
        self.valid = self._own_array("valid", n, np.bool_)
        self.baseline_in_use_mT = self._own_array("baseline_in_use_mT", n, np.float64)
        self.valid[...] = False
        self._derive_params()

    def _own_array(self, port: str, n: int, dtype: type) -> np.ndarray:
        current = self.__dict__.get(port)
        if isinstance(current, np.ndarray) and current.shape == (n,):
            current[...] = 0
            return current
        return np.zeros(n, dtype=dtype)

    def _derive_params(self) -> None:
        """Broadcast the per-channel parameters; remember a length mismatch."""
        assert self._n is not None
        n = self._n
        try:
            self._gain = broadcast_channels(self.gain, n, "gain", 1.0)
            self._offset = broadcast_channels(self.offset_mT, n, "offset_mT", 0.0)
            base = broadcast_channels(self.baseline_mT, n, "baseline_mT", 0.0)
        except ValueError as err:
            self._config_error = str(err)
            self._gain = np.ones(n)
            self._offset = np.zeros(n)
            base = np.zeros(n)
        else:
            self._config_error = None
        if not bool(self.calibration_enabled):
            self._gain = np.ones(n)
            self._offset = np.zeros(n)
        self._baseline = base
        self.baseline_in_use_mT[...] = base
        self._describe_calibration()
        self.baseline_ready = self.baseline_mT is not None and self._config_error is None
        self._scale_mT = float(self.full_scale_mT) / float(self.full_scale_counts)
        self._limit_counts = float(self.full_scale_counts) - float(self.saturation_margin_counts)

    def _describe_calibration(self) -> None:
        active = bool(np.any(self._gain != 1.0) or np.any(self._offset != 0.0))
        self.calibration_active = active
        if not bool(self.calibration_enabled):
            self.calibration_info = "off"
        elif not active:
            self.calibration_info = "none"
        else:
            source = str(self.calibration_source) or "params"
            made = str(self.calibration_created_utc)
            self.calibration_info = f"{source}, made {made}" if made else source

    def effective_calibration(self) -> tuple[np.ndarray, np.ndarray]:
        """(gain, offset_mT) applied per channel, each (n,), after ``calibration_enabled``.

        Raises
        ------
        ValueError
            Before the channel count is known.
        """
        if self._n is None:
            raise ValueError("the channel count is not known yet (block not wired)")
        return self._gain.copy(), self._offset.copy()

    def calibrated_field_mT(self, counts: np.ndarray) -> np.ndarray:
        """Counts to field through this block's scale and calibration, before the baseline.

        ``gain * (counts * full_scale_mT / full_scale_counts - offset_mT)``, shape (n,)
        mT: what a baseline captured from ``counts`` would be (``plc baseline`` and the
        simulated machine's start-up baseline).

        Raises
        ------
        ValueError
            Before the channel count is known.
        """
        gain, offset = self.effective_calibration()
        field: np.ndarray = gain * (np.asarray(counts, dtype=float) * self._scale_mT - offset)
        return field

    def on_param_changed(self, key: str) -> None:
        """Re-derive the scaled per-channel arrays; refuse a wrong-length array.

        Raises
        ------
        ValueError
            When a per-channel value does not match the channel count (the previous
            value is kept).
        """
        if self._n is None:
            if key in _CHANNEL_PARAMS:
                self._accepted[key] = self.__dict__[key]
            return
        self._derive_params()
        if self._config_error is not None:
            message = self._config_error
            if key in _CHANNEL_PARAMS:
                self.__dict__[key] = self._accepted[key]
            self._derive_params()
            raise ValueError(message)
        if key in _CHANNEL_PARAMS:
            self._accepted[key] = self.__dict__[key]

    def call(self, ctx: CycleContext) -> None:
        """Convert one cycle of counts; see the class docstring."""
        counts = self.counts
        if not isinstance(counts, np.ndarray):
            counts = np.atleast_1d(np.asarray(counts))
        if self._n is None or counts.shape != (self._n,):
            self._allocate(int(counts.size))
        age = float(self.calibration_age_at_start_s)
        self.calibration_age_s = age + ctx.now_s if age >= 0.0 and self.calibration_active \
            else -1.0
        if self._config_error is not None:
            self._fail_all()
            if not self._config_latched:
                self._config_latched = True
                self.fault(ctx, "adc_config", self._config_error, Severity.ERROR)
            return
        capture_edge = bool(self.capture_baseline) and not self._prev_capture
        self._prev_capture = bool(self.capture_baseline)
        if capture_edge and self._capture_left == 0:
            self._start_capture()

        quality = self.input_quality("counts")
        if quality is Quality.BAD:
            self._fail_all()
            self.input_stale = False
            if not self._bad_latched:
                self._bad_latched = True
                self.fault(ctx, "adc_input_bad",
                           "ADC counts are BAD: all channels invalid", Severity.ERROR)
            return
        self._bad_latched = False
        if quality is Quality.STALE:
            # Holding the last good outputs is safer for the estimator than fresh
            # zeros; the flag lets the tracking layer decide whether to move.
            self.input_stale = True
            return
        self.input_stale = False

        raw = self._raw
        np.copyto(raw, counts, casting="unsafe")
        valid = self._valid_now
        np.abs(raw, out=self._work)
        np.less(self._work, self._limit_counts, out=valid)  # NaN compares False
        work = self._work
        np.multiply(raw, self._scale_mT, out=work)
        work -= self._offset
        work *= self._gain
        valid &= np.isfinite(work)

        if self._capture_left > 0:
            self._accumulate(ctx, work, valid)

        work -= self._baseline
        np.copyto(self.field_mT, work, where=valid)
        np.copyto(self.valid, valid)
        n_bad = int(self._n - np.count_nonzero(valid)) if self._n else 0
        self.bad_channels = n_bad
        self.ok = n_bad <= int(self.max_bad_channels)
        self._report_channels(ctx, counts, valid, n_bad)

    def _fail_all(self) -> None:
        self.valid[...] = False
        self.bad_channels = int(self._n or 0)
        self.ok = False
        self._prev_valid[...] = False

    def _start_capture(self) -> None:
        self._sum[...] = 0.0
        self._count[...] = 0
        self._capture_left = int(self.baseline_samples)
        self.baseline_busy = True
        self.baseline_ready = False

    def _accumulate(self, ctx: CycleContext, calibrated: np.ndarray, valid: np.ndarray) -> None:
        np.add(self._sum, calibrated, out=self._sum, where=valid)
        self._count += valid
        self._capture_left -= 1
        if self._capture_left > 0:
            return
        have = self._count > 0
        np.divide(self._sum, self._count, out=self._baseline, where=have)
        self.baseline_in_use_mT[...] = self._baseline
        self.baseline_busy = False
        self.baseline_ready = True
        missing = np.flatnonzero(~have)
        if missing.size:
            self.fault(ctx, "adc_baseline_incomplete",
                       f"no valid sample during the baseline capture for {_names(missing)}; "
                       "their previous baseline is kept", Severity.WARNING)

    def _report_channels(self, ctx: CycleContext, counts: np.ndarray, valid: np.ndarray,
                         n_bad: int) -> None:
        newly_bad = np.flatnonzero(self._prev_valid & ~valid)
        np.copyto(self._prev_valid, valid)
        limit = int(self.max_bad_channels)
        if n_bad > limit:
            if not self._too_many_latched:
                self._too_many_latched = True
                bad = np.flatnonzero(~valid)
                self.fault(ctx, "adc_too_many_bad",
                           f"{n_bad} invalid channels (limit {limit}): {_names(bad)}",
                           Severity.ERROR)
            return
        self._too_many_latched = False
        if newly_bad.size:
            details = ", ".join(
                f"{channel_name(int(i))}={_count_text(counts[int(i)])}" for i in newly_bad[:8]
            )
            self.fault(ctx, "adc_channel_invalid",
                       f"channel(s) saturated, out of range or not finite "
                       f"(|counts| must stay below {self._limit_counts:g}): {details}",
                       Severity.WARNING)


def _count_text(value: Any) -> str:
    v = float(value)
    return f"{v:g}" if np.isfinite(v) else str(v)
