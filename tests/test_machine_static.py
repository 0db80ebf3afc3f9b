"""The main job end to end on the virtual clock: ADC (Modbus) -> low-pass -> LM pose ->
CDPR axis -> tracker -> four CiA 402 drives (CANopen, python-can virtual bus), with the
simulators and the physics twin in-process (tools/simulation/machine.py), and the same in a
process of their own (``simulation.devices: processes``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from machine_rig import CHANNELS, CYCLE_S, WINCHES, machine_rig

from runtime.plc import PlcState
from runtime.process_image import Quality
from runtime.task import Task


@pytest.mark.parametrize("devices", ["in_process", "processes"])
def test_static_run_boots_drives_reads_every_channel_and_localizes(devices: str) -> None:
    seen: list[tuple[int, Quality]] = []
    with machine_rig(scenario="static", overrides=[f"simulation.devices={devices}"]) as rig:

        def observe(task: Task, now_s: float) -> None:
            counts = rig.plc.image["adc.counts"]
            seen.append((int(np.asarray(counts.value).size), counts.quality))

        rig.plc.tasks[0].cycle_observers.append(observe)
        rig.plc.run(1.5)
        status = rig.plc.status()
        report = rig.machine.report()
        assert rig.plc.state is PlcState.RUN
        assert not rig.errors(), [f.as_dict() for f in rig.errors()]
        drives = status["devices"]["drives"]["drives"]
        assert sorted(drives) == list(WINCHES)
        assert {d["state"] for d in drives.values()} == {"OPERATION_ENABLED"}
        assert status["devices"]["drives"]["safe_state"] is False
        # 100 cycles per virtual second, one ADC read per cycle, all 25 channels good.
        assert status["cycles"] == 150
        assert status["tasks"]["capsule"]["interval_ms"] == CYCLE_S * 1e3
        assert math.isclose(rig.plc.time_s, 1.49)
        assert status["devices"]["adc"]["stats"]["reads"] == 150
        assert status["devices"]["adc"]["stats"]["timeouts"] == 0
        assert len(seen) == 150
        assert all(n == CHANNELS for n, _ in seen)
        assert all(q is Quality.GOOD for _, q in seen[2:])  # prefetch: first sample owed
        assert bool(rig.value("sensors.ok"))
        assert int(rig.value("sensors.bad_channels")) == 0
        assert bool(rig.value("pose.ok"))
        loc = report["localization"]
        assert loc["samples"] == 100  # 1.5 s less the 0.5 s warm-up
        assert loc["lost_or_unconverged"] == 0
        for axis in "xyz":
            assert loc["rmse_mm"][axis] < 0.5, loc["rmse_mm"]
        # Static scenario: the magnet 40 mm above the array centre, the EE at home.
        assert abs(float(rig.value("pose.z_mm")) - 40.0) < 1.0
        assert report["tracking"]["ee_range_mm"] == {"x": [0.0, 0.0], "y": [0.0, 0.0]}


def _run_sampled(scenario: str, seconds: float, devices: str = "in_process",
                 ) -> tuple[list[tuple[float, ...]], dict[str, Any]]:
    samples: list[tuple[float, ...]] = []
    with machine_rig(scenario=scenario, overrides=[f"simulation.devices={devices}"]) as rig:
        image = rig.plc.image

        def observe(task: Task, now_s: float) -> None:
            samples.append((now_s, float(image["pose.x_mm"].value),
                            float(image["pose.y_mm"].value), float(image["pose.z_mm"].value),
                            float(image["pose.theta_deg"].value),
                            float(image["axis.ee_x_mm"].value),
                            float(image["axis.ee_y_mm"].value),
                            *np.asarray(image["drives.winch1.position_actual"].value,
                                        dtype=float).ravel()))

        rig.plc.tasks[0].cycle_observers.append(observe)
        # Two runs back to back: a resumed run goes on where the first one stopped.
        rig.plc.run(seconds / 2)
        rig.plc.run(seconds / 2)
        assert rig.plc.state is PlcState.RUN
        report = rig.machine.report()
    return samples, report


def test_two_identical_runs_give_identical_estimates() -> None:
    # The intestine path moves the magnet and, through the tracker, the robot: the
    # reproducibility covers the whole closed loop, not only the estimator.
    first, report1 = _run_sampled("intestine", 1.6)
    second, report2 = _run_sampled("intestine", 1.6)
    assert len(first) == 160
    assert all(math.isclose(s[0], k * CYCLE_S, abs_tol=1e-9) for k, s in enumerate(first))
    assert first == second
    assert report1["localization"]["rmse_mm"] == report2["localization"]["rmse_mm"]
    assert report1["tracking"]["rmse_mm"] == report2["tracking"]["rmse_mm"]
    # Not trivially equal: the estimate varies and the robot moved.
    assert len({s[1] for s in first}) > 100
    assert max(abs(s[5]) for s in first) > 1.0


def test_devices_in_their_own_process_give_the_same_run_sample_by_sample() -> None:
    inside, report1 = _run_sampled("intestine", 1.6)
    outside, report2 = _run_sampled("intestine", 1.6, "processes")
    assert len(outside) == 160
    assert inside == outside
    assert report1["tracking"]["rmse_mm"] == report2["tracking"]["rmse_mm"]
