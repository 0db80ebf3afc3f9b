"""Benchmark of one cycle's CANopen exchange against bare python-can, for ``plc bench``.

Runs its own master and simulated drives on a private virtual channel; needs no PLC.
"""

from __future__ import annotations

import time
import uuid
from typing import Any

import can
import numpy as np

from runtime.drivers.canopen.master import CanopenMaster
from runtime.faults import Fault
from runtime.process_image import ProcessImage
from tools.sim.canopen_drive import DEFAULT_EDS, SimulatedCanopenDrives

N_DRIVES = 4


def _stats_ms(samples_s: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_s) * 1000.0
    return {"median_ms": float(np.median(arr)), "p99_ms": float(np.percentile(arr, 99)),
            "max_ms": float(arr.max())}


def _bare_exchange(cycles: int) -> list[float]:
    """4 RPDO + SYNC one way, 4 TPDO back, between two buses in one thread."""
    channel = f"bench-bare-{uuid.uuid4().hex[:8]}"
    master = can.Bus(interface="virtual", channel=channel)
    drives = can.Bus(interface="virtual", channel=channel)
    out = []
    try:
        rpdos = [can.Message(arbitration_id=0x200 + n, data=bytes(6), is_extended_id=False)
                 for n in range(1, N_DRIVES + 1)]
        sync = can.Message(arbitration_id=0x80, data=b"", is_extended_id=False)
        tpdos = [can.Message(arbitration_id=0x180 + n, data=bytes(6), is_extended_id=False)
                 for n in range(1, N_DRIVES + 1)]
        for _ in range(cycles):
            t0 = time.perf_counter()
            for m in rpdos:
                master.send(m)
            master.send(sync)
            for _ in range(N_DRIVES + 1):
                drives.recv(1.0)
            for m in tpdos:
                drives.send(m)
            for _ in range(N_DRIVES):
                master.recv(1.0)
            out.append(time.perf_counter() - t0)
    finally:
        master.shutdown()
        drives.shutdown()
    return out


def _master_exchange(cycles: int) -> tuple[list[float], int]:
    channel = f"bench-master-{uuid.uuid4().hex[:8]}"
    settings: dict[str, Any] = {
        "interface": "virtual", "channel": channel,
        "drives": {f"winch{n}": {"node_id": n, "eds": str(DEFAULT_EDS)}
                   for n in range(1, N_DRIVES + 1)},
    }
    image = ProcessImage()
    for var in CanopenMaster.declare_variables("drives", settings):
        image.add(var)
    faults: list[Fault] = []
    sims = SimulatedCanopenDrives.from_settings(settings)
    sims.start()
    master = CanopenMaster("drives", settings, image, faults.append)
    samples = []
    try:
        master.open()
        for n in range(1, N_DRIVES + 1):
            image[f"drives.winch{n}.enable"].set(True)
        now_s = 0.0
        for k in range(cycles + 10):
            t0 = time.perf_counter()
            master.write_outputs(now_s)
            master.await_inputs(0.5)
            master.read_inputs(now_s + 0.01)
            if k >= 10:  # the first cycles enable the drives
                samples.append(time.perf_counter() - t0)
            now_s += 0.01
    finally:
        master.close()
        sims.stop()
    return samples, len(faults)


def bench_canopen_exchange(cycles: int = 500) -> dict[str, Any]:
    """Time one cycle's exchange (4 RPDO + SYNC + 4 TPDO) through the master.

    Parameters
    ----------
    cycles
        Exchanges timed in each of the two measurements.

    Returns
    -------
    dict
        ``{"cycles", "master": {"median_ms", "p99_ms", "max_ms"}, "bare_python_can":
        {...}, "overhead_median_ms", "faults"}``; the master's time is write_outputs +
        await_inputs + read_inputs with the simulated drives answering from their own
        threads, the baseline is the same 9 frames between two virtual buses in one
        thread, measured in the same run.
    """
    if cycles < 1:
        raise ValueError(f"expected cycles >= 1, found {cycles}")
    bare = _bare_exchange(cycles)
    samples, n_faults = _master_exchange(cycles)
    master_stats = _stats_ms(samples)
    bare_stats = _stats_ms(bare)
    return {
        "cycles": cycles,
        "master": master_stats,
        "bare_python_can": bare_stats,
        "overhead_median_ms": master_stats["median_ms"] - bare_stats["median_ms"],
        "faults": n_faults,
    }
