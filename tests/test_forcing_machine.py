"""Forcing on the capsule machine (simulated devices, virtual clock), cycle by cycle."""

from __future__ import annotations

import numpy as np
from machine_rig import CAPSULE, CHANNELS, machine_rig

from runtime.function_block import FunctionBlock
from runtime.plc import Plc, PlcState


def _block(plc: Plc, name: str) -> FunctionBlock:
    return next(b for b in plc.blocks() if b.name == name)


def _record_latches(plc: Plc, device: str, name: str) -> list[np.ndarray]:
    """What the device latched into ``name`` each cycle, taken right after its latch
    (before the force table applies)."""
    driver = next(d for d in plc.drivers if d.name == device)
    latched: list[np.ndarray] = []
    read = driver.read_inputs

    def recording(now_s: float) -> None:
        read(now_s)
        latched.append(np.array(plc.image[name].value, copy=True))

    driver.read_inputs = recording  # type: ignore[method-assign]
    return latched


def test_a_forced_sensor_reaches_the_block_the_same_cycle_and_release_the_next() -> None:
    with machine_rig(CAPSULE, "static") as rig:
        latched = _record_latches(rig.plc, "adc", "adc.counts")
        rig.step(20)
        adc = _block(rig.plc, "adc_field")
        forced = np.full(CHANNELS, 123, dtype=np.int64)
        rig.plc.force("adc.counts", forced.tolist(), "test")
        rig.step()
        # The cycle that took the force: the block read the forced counts, while the
        # device latched its own.
        np.testing.assert_array_equal(adc.counts, forced)
        np.testing.assert_array_equal(rig.value("adc.counts"), forced)
        assert not np.array_equal(latched[-1], forced)
        rig.step(3)
        np.testing.assert_array_equal(adc.counts, forced)
        rig.plc.release_force("adc.counts", "test")
        rig.step()
        # The first cycle after the release: the device's counts, in the image and in
        # the block.
        np.testing.assert_array_equal(rig.value("adc.counts"), latched[-1])
        np.testing.assert_array_equal(adc.counts, latched[-1])
        assert not np.array_equal(latched[-1], forced)
        assert rig.state() is PlcState.RUN, rig.errors()
