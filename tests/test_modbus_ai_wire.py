"""ModbusAnalogInput against a real pymodbus server on 127.0.0.1 (the simulated module)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from runtime.drivers.modbus.analog_input import ModbusAnalogInput
from runtime.errors import ConfigError, DriverError
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality
from tools.sim.modbus_adc import SimulatedAdcModule

DT_S = 0.01
BASE: dict[str, Any] = {
    "registers": {"channels": 25, "scale": 40.0 / 32767.0, "unit": "mT"},
    "timeout_ms": 100.0,
    "reconnect_ms": 20.0,
    "stale_after_ms": 30.0,
}


class Rig:
    """A simulated module, a driver on it, and the faults it reported."""

    def __init__(self, settings: dict[str, Any]) -> None:
        self.sim = SimulatedAdcModule(settings)
        self.sim.start()
        self.image = ProcessImage()
        self.faults: list[Fault] = []
        self.driver = ModbusAnalogInput(
            "adc", {**settings, "port": self.sim.port}, self.image, self.faults.append
        )
        self.cycle = 0

    def step(self) -> None:
        """One cycle on a virtual clock: latch, (no blocks), publish."""
        now_s = self.cycle * DT_S
        self.driver.await_inputs(1.0)
        self.driver.read_inputs(now_s)
        self.driver.write_outputs(now_s)
        self.cycle += 1

    @property
    def counts(self) -> Any:
        return self.image["adc.counts"]

    def close(self) -> None:
        self.driver.close()
        self.sim.stop()


@pytest.fixture
def rig() -> Iterator[Rig]:
    r = Rig(BASE)
    r.driver.open()
    yield r
    r.close()


def _layouts() -> list[tuple[str, str, str]]:
    return [
        (dt, bo, wo)
        for dt in ("int16", "uint16", "int32", "uint32", "float32", "float64")
        for bo in ("big", "little")
        for wo in ("big", "little")
    ]


HAND = {  # value and its registers in big byte / big word order
    "int16": (-2, [0xFFFE]),
    "uint16": (0xBEEF, [0xBEEF]),
    "int32": (-65536, [0xFFFF, 0x0000]),
    "uint32": (0x12345678, [0x1234, 0x5678]),
    "float32": (-2.5, [0xC020, 0x0000]),
    "float64": (1.0, [0x3FF0, 0, 0, 0]),
}


@pytest.mark.parametrize(("data_type", "byte_order", "word_order"), _layouts())
def test_each_layout_decoded_on_the_wire(data_type: str, byte_order: str, word_order: str) -> None:
    settings = {
        **BASE,
        "registers": {
            "channels": 3,
            "function": "holding" if data_type.startswith("u") else "input",
            "start_address": 100,
            "data_type": data_type,
            "byte_order": byte_order,
            "word_order": word_order,
            "scale": [1.0, 2.0, 0.5],
            "offset": 1.0,
        },
    }
    value, regs = HAND[data_type]
    regs = list(regs)
    if word_order == "little":
        regs = regs[::-1]
    if byte_order == "little":
        regs = [((r & 0xFF) << 8) | (r >> 8) for r in regs]
    r = Rig(settings)
    try:
        r.sim.set_registers(np.array(regs * 3, dtype=np.uint16))
        r.driver.open()
        r.step()
        values = r.image["adc.values"]
        np.testing.assert_allclose(values.value, np.array([1.0, 2.0, 0.5]) * value + 1.0)
        expected_counts = np.clip(np.rint(value), -(2**31), 2**31 - 1)
        np.testing.assert_array_equal(r.counts.value, [expected_counts] * 3)
        assert values.quality is Quality.GOOD and r.image["adc.ok"].value is True
    finally:
        r.close()


def test_25_channels_read_every_cycle(rig: Rig) -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        counts = rng.integers(-32768, 32767, size=25).astype(np.int16)
        rig.sim.set_counts(counts)
        rig.step()
        np.testing.assert_array_equal(rig.counts.value, counts)
        np.testing.assert_allclose(rig.image["adc.values"].value, counts * 40.0 / 32767.0)
        assert rig.counts.quality is Quality.GOOD
    assert rig.driver.stats.reads >= 20
    assert not rig.faults


def test_timeout_marks_stale_then_bad_and_reports_once(rig: Rig) -> None:
    rig.sim.set_counts(np.full(25, 7, dtype=np.int16))
    rig.step()
    rig.sim.go_silent()
    qualities = []
    for _ in range(8):
        rig.step()
        qualities.append(rig.counts.quality)
    # stale_after_ms = 30 at 10 ms cycles: two STALE cycles, then BAD.
    assert qualities[:2] == [Quality.STALE, Quality.STALE]
    assert set(qualities[2:]) == {Quality.BAD}
    np.testing.assert_array_equal(rig.counts.value, np.full(25, 7))  # last values kept
    assert rig.image["adc.ok"].value is False
    errors = [f for f in rig.faults if f.severity is Severity.ERROR]
    assert [f.code for f in errors] == ["modbus_timeout"]
    rig.sim.go_silent(False)
    rig.sim.set_counts(np.full(25, 9, dtype=np.int16))
    for _ in range(30):
        rig.step()
        if rig.counts.quality is Quality.GOOD:
            break
    assert rig.counts.quality is Quality.GOOD
    np.testing.assert_array_equal(rig.counts.value, np.full(25, 9))
    assert [f.code for f in rig.faults] == ["modbus_timeout", "modbus_recovered"]
    assert rig.faults[-1].severity is Severity.INFO


def test_server_restart_survived(rig: Rig) -> None:
    rig.sim.set_counts(np.full(25, 1, dtype=np.int16))
    rig.step()
    rig.sim.restart()
    rig.sim.set_counts(np.full(25, 2, dtype=np.int16))
    for _ in range(50):
        rig.step()
        if rig.counts.quality is Quality.GOOD and rig.counts.value[0] == 2:
            break
    np.testing.assert_array_equal(rig.counts.value, np.full(25, 2))
    assert rig.counts.quality is Quality.GOOD
    assert rig.driver.stats.reconnects >= 1


def test_unplugged_module_reconnects_in_background(rig: Rig) -> None:
    rig.step()
    rig.sim.unplug()
    for _ in range(5):
        rig.step()
    assert rig.counts.quality is Quality.BAD
    assert [f.code for f in rig.faults] == ["modbus_timeout"]
    assert "not connected" in rig.driver.health.last_message or "lost" in (
        rig.driver.health.last_message
    )
    rig.sim.plug_in()
    rig.sim.set_counts(np.full(25, 5, dtype=np.int16))
    for _ in range(2000):  # bounded: reconnect_ms = 20 of real time
        rig.step()
        if rig.counts.quality is Quality.GOOD:
            break
    assert rig.counts.quality is Quality.GOOD
    np.testing.assert_array_equal(rig.counts.value, np.full(25, 5))


def test_exception_response_handled(rig: Rig) -> None:
    rig.step()
    rig.sim.answer_exception(2)
    for _ in range(5):
        rig.step()
    assert rig.counts.quality is Quality.BAD
    errors = [f for f in rig.faults if f.severity is Severity.ERROR]
    assert [f.code for f in errors] == ["modbus_exception"]
    assert "illegal data address" in errors[0].message
    rig.sim.answer_exception(None)
    rig.step()
    assert rig.counts.quality is Quality.GOOD


def test_prefetch_takes_the_read_sent_at_publish() -> None:
    r = Rig({**BASE, "read_mode": "prefetch"})
    try:
        r.sim.set_counts(np.full(25, 3, dtype=np.int16))
        r.driver.open()
        r.step()  # latch (values from open), publish sends read #1
        r.sim.set_counts(np.full(25, 4, dtype=np.int16))
        r.step()  # latch read #1 (counts 3 or 4, it may already see 4), send read #2
        r.step()  # latch read #2: certainly 4
        np.testing.assert_array_equal(r.counts.value, np.full(25, 4))
        assert r.counts.quality is Quality.GOOD
        # The stamp is the publish time of the cycle that sent the read.
        assert r.counts.timestamp_s == pytest.approx(1 * DT_S)
    finally:
        r.close()


def test_more_channels_than_one_read_holds() -> None:
    settings = {**BASE, "registers": {"channels": 300, "data_type": "int16"}}
    r = Rig(settings)
    try:
        counts = (np.arange(300) - 150).astype(np.int16)
        r.sim.set_counts(counts)
        r.driver.open()
        r.step()
        np.testing.assert_array_equal(r.counts.value, counts)
    finally:
        r.close()


def test_open_fails_cleanly_when_unreachable_or_wrong_map() -> None:
    sim = SimulatedAdcModule(BASE)
    port = sim.start()
    try:
        wrong = {**BASE, "port": port, "registers": {"channels": 25, "start_address": 10}}
        drv = ModbusAnalogInput("adc", wrong, ProcessImage(), lambda f: None)
        with pytest.raises(DriverError, match="illegal data address"):
            drv.open()
        drv.close()
    finally:
        sim.stop()
    drv = ModbusAnalogInput("adc", {**BASE, "port": port}, ProcessImage(), lambda f: None)
    with pytest.raises(DriverError, match="cannot connect"):
        drv.open()
    drv.close()


def test_settings_errors_name_the_key() -> None:
    with pytest.raises(ConfigError) as info:
        ModbusAnalogInput.declare_variables(
            "adc", {"registers": {"channels": 0, "data_type": "int8"}, "colour": 1}
        )
    text = str(info.value)
    assert "adc.colour: unknown key" in text
    assert "adc.registers.channels: expected a value >= 1, found 0" in text
    assert "adc.registers.data_type: expected one of" in text
    with pytest.raises(ConfigError, match=r"adc.registers: scale: expected one number or 25"):
        ModbusAnalogInput.declare_variables(
            "adc", {"registers": {"channels": 25, "scale": [1.0, 2.0]}}
        )


def test_declared_variables() -> None:
    names = {v.name: v for v in ModbusAnalogInput.declare_variables("adc", BASE)}
    assert set(names) == {"adc.counts", "adc.values", "adc.ok"}
    assert names["adc.counts"].shape == (25,) and names["adc.counts"].iec_type.value == "DINT"
    assert names["adc.values"].iec_type.value == "LREAL" and names["adc.values"].unit == "mT"
