"""Cost of the generic fieldbus mapping, for ``plc bench``: per mapped CANopen PDO and per
Modbus request block, beside bare python-can and bare pymodbus in the same run.

Each figure is a difference of medians between a device with more and with fewer
PDOs (blocks), divided by the count added, so that the fixed cost of a cycle (SYNC,
locking, the job hand-off) cancels out. Everything runs in-process: a virtual CAN
bus with the simulated node, the simulated I/O coupler on 127.0.0.1.
"""

from __future__ import annotations

import time
import uuid
from typing import Any

import can
import numpy as np
from pymodbus.client import ModbusTcpClient

from runtime.drivers.base import Driver
from runtime.drivers.canopen.master import CanopenMaster
from runtime.drivers.modbus.device import ModbusDevice
from runtime.process_image import ProcessImage
from tools.sim.canopen_drive import SimulatedCanopenDrives
from tools.sim.modbus_coupler import SimulatedIoCoupler

VENDOR_EDS = "io_config/eds/nm_s200.eds"
TPDO_OBJECTS = (0x6041, 0x6064, 0x606C, 0x6077)
RPDO_OBJECTS = (0x6040, 0x607A, 0x60FF, 0x6071)


def _median_ms(samples: list[float]) -> float:
    return float(np.median(np.asarray(samples))) * 1000.0


def _canopen_cycle(n_pdos: int, cycles: int) -> float:
    from pathlib import Path

    eds = str(Path(__file__).resolve().parents[2] / VENDOR_EDS)
    channel = f"bench-map-{uuid.uuid4().hex[:8]}"
    settings: dict[str, Any] = {
        "interface": "virtual", "channel": channel, "heartbeat_consumer_ms": 0,
        "nodes": {"n": {"node_id": 1, "eds": eds,
                        "tpdos": [{"objects": [o]} for o in TPDO_OBJECTS[:n_pdos]],
                        "rpdos": [{"objects": [o]} for o in RPDO_OBJECTS[:n_pdos]]}}}
    image = ProcessImage()
    for var in CanopenMaster.declare_variables("bus", settings):
        image.add(var)
    sims = SimulatedCanopenDrives.from_settings(settings)
    sims.start()
    try:
        return _exchange_ms(CanopenMaster("bus", settings, image, lambda f: None), cycles)
    finally:
        sims.stop()


def _exchange_ms(driver: Driver, cycles: int) -> float:
    """Median time (ms) of one virtual-clock exchange: publish, wait, latch."""
    samples = []
    try:
        driver.open()
        now_s = 0.0
        for _ in range(cycles):
            t0 = time.perf_counter()
            driver.write_outputs(now_s)
            driver.await_inputs(1.0)
            driver.read_inputs(now_s + 0.01)
            samples.append(time.perf_counter() - t0)
            now_s += 0.01
    finally:
        driver.close()
    return _median_ms(samples)


def _bare_can(n_frames: int, cycles: int) -> float:
    channel = f"bench-bare-map-{uuid.uuid4().hex[:8]}"
    a = can.Bus(interface="virtual", channel=channel)
    b = can.Bus(interface="virtual", channel=channel)
    msg = can.Message(arbitration_id=0x201, data=bytes(8), is_extended_id=False)
    samples = []
    try:
        for _ in range(cycles):
            t0 = time.perf_counter()
            for _ in range(n_frames):  # one frame each way per PDO pair
                a.send(msg)
                b.recv(1.0)
                b.send(msg)
                a.recv(1.0)
            samples.append(time.perf_counter() - t0)
    finally:
        a.shutdown()
        b.shutdown()
    return _median_ms(samples)


def _modbus_cycle(port: int, n_blocks: int, cycles: int) -> float:
    blocks = {f"b{k}": {"function": "read_holding_registers", "address": 10 * k, "count": 10,
                        "points": {f"v{k}": {"at": 0}}} for k in range(n_blocks)}
    image = ProcessImage()
    settings = {"port": port, "timeout_ms": 500.0, "blocks": blocks}
    return _exchange_ms(ModbusDevice("io", settings, image, lambda f: None), cycles)


def _bare_pymodbus(port: int, n_blocks: int, cycles: int) -> float:
    client = ModbusTcpClient("127.0.0.1", port=port, timeout=1.0)
    samples = []
    try:
        client.connect()  # type: ignore[no-untyped-call]
        for _ in range(cycles):
            t0 = time.perf_counter()
            for k in range(n_blocks):
                client.read_holding_registers(10 * k, count=10, device_id=1)
            samples.append(time.perf_counter() - t0)
    finally:
        client.close()  # type: ignore[no-untyped-call]
    return _median_ms(samples)


def bench_fieldbus_mapping(cycles: int = 300) -> dict[str, Any]:
    """Per mapped PDO and per Modbus block cost of one cycle, with bare baselines.

    Returns
    -------
    dict
        ``canopen``: medians (ms) of a cycle with 1 and with 4 TPDO+RPDO pairs, the
        cost per added PDO (ms, RPDO or TPDO), and the bare python-can cost per frame
        pair sent and received; ``modbus``: medians with 1 and 4 read blocks of 10
        holding registers, the cost per added block, and bare pymodbus per request.
    """
    if cycles < 10:
        raise ValueError(f"expected cycles >= 10, found {cycles}")
    one = _canopen_cycle(1, cycles)
    four = _canopen_cycle(4, cycles)
    bare1, bare4 = _bare_can(1, cycles), _bare_can(4, cycles)
    coupler = SimulatedIoCoupler((1,))
    try:
        m1 = _modbus_cycle(coupler.port, 1, cycles)
        m4 = _modbus_cycle(coupler.port, 4, cycles)
        p1 = _bare_pymodbus(coupler.port, 1, cycles)
        p4 = _bare_pymodbus(coupler.port, 4, cycles)
    finally:
        coupler.close()
    return {
        "cycles": cycles,
        "canopen": {
            "cycle_1_pdo_pair_median_ms": one, "cycle_4_pdo_pairs_median_ms": four,
            "per_pdo_ms": (four - one) / 6.0,
            "bare_python_can_per_pdo_ms": (bare4 - bare1) / 6.0,
        },
        "modbus": {
            "cycle_1_block_median_ms": m1, "cycle_4_blocks_median_ms": m4,
            "per_block_ms": (m4 - m1) / 3.0,
            "bare_pymodbus_per_request_ms": (p4 - p1) / 3.0,
        },
    }
