"""Simulated CANopen drives: SDO, SYNC callback, PDO length error, standalone runner, bench."""

from __future__ import annotations

import threading

import can
import numpy as np
from canopen_rig import Capture, rig, settings_for, unique_channel

from runtime.drivers.canopen.master import CanopenMaster
from runtime.process_image import ProcessImage
from tools.bench.canopen import bench_canopen_exchange
from tools.sim.canopen_drive import SimulatedCanopenDrives, run_drive_simulator


def test_sync_callback_sees_positions_after_all_drives() -> None:
    seen: list[np.ndarray] = []
    with rig(n_drives=2, positions=[10, 20]) as (r, _):
        r.sim.on_sync = seen.append
        r.cycle(3)
        r.master.await_inputs(0.5)
    assert len(seen) >= 2
    assert all(s.dtype == np.int64 and s.shape == (2,) for s in seen)
    assert seen[-1].tolist() == [10, 20]


def test_sdo_reads_live_statusword_and_rpdo_length_error() -> None:
    with rig(n_drives=1, capture=True) as (r, cap):
        assert cap is not None
        r.cycle(2)
        sw = int.from_bytes(r.master.sdo_upload(1, 0x6041, 0), "little")  # between cycles
        assert sw == r.sim.model(1).statusword()
        cap.frames()
        cap.bus.send(can.Message(arbitration_id=0x201, data=b"\x06", is_extended_id=False))
        cap.bus.send(can.Message(arbitration_id=0x080, data=b"", is_extended_id=False))
        r.master.await_inputs(0.5)
        r.cycle(2)
        assert "EMCY 0x8210" in r.fault_codes()


def test_standalone_simulator_runs_until_stopped() -> None:
    channel = unique_channel("sa")
    settings = settings_for(channel, 2, heartbeat_consumer_ms=0)
    stop = threading.Event()
    runner = threading.Thread(target=run_drive_simulator,
                              args=(settings, "virtual", channel, stop))
    cap = Capture(channel)
    runner.start()
    try:
        assert cap.bus.recv(5.0) is not None  # a power-on boot-up frame
        image = ProcessImage()
        for v in CanopenMaster.declare_variables("drives", settings):
            image.add(v)
        master = CanopenMaster("drives", settings, image, lambda f: None)
        try:
            master.open()
            for n in (1, 2):
                image[f"drives.winch{n}.enable"].set(True)
            now = 0.0
            for _ in range(6):
                master.await_inputs(0.5)
                master.read_inputs(now)
                master.write_outputs(now)
                now += 0.01
            master.await_inputs(0.5)
            master.read_inputs(now)
            assert image["drives.winch2.operation_enabled"].value
        finally:
            master.close()
    finally:
        stop.set()
        runner.join(5.0)
        cap.close()
    assert not runner.is_alive()


def test_simulator_start_stop_twice_is_safe() -> None:
    sims = SimulatedCanopenDrives({"a": 1}, channel=unique_channel())
    sims.start()
    sims.stop()
    sims.stop()


def test_bench_reports_both_measurements() -> None:
    result = bench_canopen_exchange(20)
    assert result["cycles"] == 20
    assert result["faults"] == 0
    for key in ("master", "bare_python_can"):
        assert set(result[key]) == {"median_ms", "p99_ms", "max_ms"}
        assert result[key]["median_ms"] > 0
