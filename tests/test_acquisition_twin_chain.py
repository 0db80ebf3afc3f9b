"""Twin counts -> AdcToField (baseline captured with the magnet absent) -> LowPass."""

from __future__ import annotations

import numpy as np

from function_blocks.acquisition.adc import AdcToField
from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.filters.lowpass import LowPass
from runtime.faults import Fault
from runtime.function_block import CycleContext
from tools.twin.error_model import ErrorModel
from tools.twin.plant import PhysicsTwin


def test_chain_recovers_field() -> None:
    twin = PhysicsTwin(CdprGeometry.square_frame(), scenario="static",
                       error_model=ErrorModel.standard(hall_gain_rel=0.0), seed=8)
    n = 25
    adc = AdcToField("adc", params={"baseline_samples": 200},
                     shapes={p: (n,) for p in ("counts", "field_mT", "valid",
                                               "baseline_in_use_mT")})
    lp = LowPass("lp", params={"kind": "butterworth", "cutoff_hz": 2.0, "order": 2},
                 shapes={"x": (n,), "y": (n,), "valid": (n,)})
    faults: list[Fault] = []
    twin.set_magnet_present(False)
    for k in range(400):
        ctx = CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k, report=faults.append)
        if k == 201:
            twin.set_magnet_present(True)
        twin.step(ctx.now_s, np.zeros(4))
        adc.counts[...] = twin.adc_counts()
        adc.capture_baseline = k >= 1
        adc.call(ctx)
        lp.x[...] = adc.field_mT
        lp.valid[...] = adc.valid
        lp.call(ctx)
    assert faults == []
    assert adc.baseline_ready and adc.valid.all()
    np.testing.assert_allclose(adc.baseline_in_use_mT, twin.background_mT(), atol=0.003)
    # 2 Hz low-pass averages the 0.01 mT noise down to a few uT.
    np.testing.assert_allclose(lp.y, twin.truth().bz_true_mT, atol=0.006)
