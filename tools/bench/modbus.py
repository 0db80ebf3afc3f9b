"""Benchmark of the Modbus analog-input read: our driver next to a bare pymodbus read.

Both read the same 25-register block from the same simulated module on 127.0.0.1 in
the same run, interleaved cycle by cycle, so that the difference is the driver's own
cost (worker hand-off, decode, scaling, process-image update).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from pymodbus.client import ModbusTcpClient

from runtime.drivers.modbus.analog_input import ModbusAnalogInput
from runtime.process_image import ProcessImage
from tools.sim.modbus_adc import SimulatedAdcModule

BENCH_SETTINGS: dict[str, Any] = {
    "registers": {"channels": 25, "data_type": "int16", "scale": 40.0 / 32767.0},
    "timeout_ms": 100.0,
    "read_mode": "sync",
}


def _summary(samples_ms: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_ms)
    return {
        "p50": round(float(np.median(arr)), 4),
        "p99": round(float(np.percentile(arr, 99)), 4),
        "max": round(float(arr.max()), 4),
    }


def bench_modbus_read(cycles: int = 1000) -> dict[str, Any]:
    """Median and p99 (ms) of the driver's per-cycle read and of a bare client read.

    Parameters
    ----------
    cycles
        Reads of each kind (interleaved).

    Returns
    -------
    dict
        ``{"cycles", "channels", "driver_read_ms": {"p50","p99","max"},
        "bare_read_ms": {...}, "overhead_p50_ms"}``.
    """
    sim = SimulatedAdcModule(BENCH_SETTINGS)
    sim.start()
    image = ProcessImage()
    faults: list[Any] = []
    driver = ModbusAnalogInput(
        "adc", {**BENCH_SETTINGS, "port": sim.port}, image, faults.append
    )
    bare = ModbusTcpClient("127.0.0.1", port=sim.port, timeout=0.1, retries=0)
    driver_ms: list[float] = []
    bare_ms: list[float] = []
    try:
        driver.open()
        connect: Callable[[], bool] = bare.connect
        if not connect():
            raise RuntimeError("bare client cannot connect to the simulated module")
        counts = np.zeros(25, dtype=np.int16)
        for k in range(cycles):
            counts[:] = k % 1000
            sim.set_counts(counts)
            t0 = time.perf_counter()
            driver.read_inputs(k * 0.01)
            t1 = time.perf_counter()
            rr = bare.read_input_registers(0, count=25, device_id=1)
            t2 = time.perf_counter()
            if rr.isError():
                raise RuntimeError(f"bare read failed: {rr}")
            driver_ms.append((t1 - t0) * 1000.0)
            bare_ms.append((t2 - t1) * 1000.0)
    finally:
        close: Callable[[], None] = bare.close
        close()
        driver.close()
        sim.stop()
    drv, raw = _summary(driver_ms), _summary(bare_ms)
    return {
        "cycles": cycles,
        "channels": 25,
        "driver_read_ms": drv,
        "bare_read_ms": raw,
        "overhead_p50_ms": round(drv["p50"] - raw["p50"], 4),
        "faults": len(faults),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(bench_modbus_read(), indent=2))
