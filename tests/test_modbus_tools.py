"""The Modbus benchmark and the standalone simulator entry points."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from pymodbus.client import ModbusTcpClient

from io_config.register_map_files import load_register_map
from tools.bench.modbus import bench_modbus_read
from tools.sim.modbus_adc import run_adc_simulator
from tools.sim.modbus_drive import run_drive_simulator


def test_bench_reports_both_reads() -> None:
    out = bench_modbus_read(cycles=30)
    assert out["cycles"] == 30 and out["faults"] == 0
    for key in ("driver_read_ms", "bare_read_ms"):
        assert set(out[key]) == {"p50", "p99", "max"}
        assert 0.0 < out[key]["p50"] <= out[key]["p99"] <= out[key]["max"]


def test_standalone_adc_serves_counts_until_stopped(capsys: pytest.CaptureFixture[str]) -> None:
    stop = threading.Event()
    seen: list[float] = []

    def source(t_s: float) -> np.ndarray:
        seen.append(t_s)
        if len(seen) >= 3:
            stop.set()
        return np.full(25, 123, dtype=np.int16)

    settings = {"registers": {"channels": 25}}
    run_adc_simulator(settings, "127.0.0.1", 0, source, stop, interval_ms=1.0)
    assert len(seen) >= 3
    assert "25 channels (int16, input registers from 0) on 127.0.0.1:" in capsys.readouterr().out


def test_standalone_drives_answer_then_stop(capsys: pytest.CaptureFixture[str]) -> None:
    stop = threading.Event()
    settings = {
        "register_map": load_register_map("generic_cia402"),
        "drives": {"w1": {"device_id": 1}, "w2": {"device_id": 2}},
    }
    thread = threading.Thread(
        target=run_drive_simulator, args=(settings, "127.0.0.1", 0, stop, 1.0)
    )
    thread.start()
    try:
        port = None
        for _ in range(500):
            text = capsys.readouterr().out
            if "simulated drive w2: 127.0.0.1:" in text:
                port = int(text.split("simulated drive w2: 127.0.0.1:")[1].split()[0])
                break
            stop.wait(0.01)
        assert port is not None
        client = ModbusTcpClient("127.0.0.1", port=port, timeout=1.0)
        try:
            assert client.connect()
            rr = client.read_holding_registers(10, count=5, device_id=2)
            assert not rr.isError()
            assert rr.registers[0] & 0x4F == 0x40  # SWITCH_ON_DISABLED after self-test
        finally:
            client.close()
    finally:
        stop.set()
        thread.join(5.0)
    assert not thread.is_alive()
