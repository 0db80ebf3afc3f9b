"""ModbusDrives against simulated CiA 402 drives served by pymodbus on 127.0.0.1."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from io_config.register_map_files import load_register_map
from runtime.drivers.cia402.state import Cia402State
from runtime.drivers.modbus.drive import ModbusDrives
from runtime.errors import ConfigError
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality
from tools.sim.modbus_drive import SimulatedModbusDrives

DT_S = 0.01
S = Cia402State
NAMES = [f"winch{i}" for i in range(1, 5)]
DISABLED = (S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON)


def settings(**extra: Any) -> dict[str, Any]:
    return {
        "register_map": load_register_map("generic_cia402"),
        "timeout_ms": 100.0,
        "reconnect_ms": 20.0,
        "drives": {name: {"device_id": i} for i, name in enumerate(NAMES, start=1)},
        **extra,
    }


class Rig:
    """Simulated drives, the driver on them and a virtual-time cycle."""

    def __init__(self, port_per_drive: bool = False,
                 sim_options: dict[str, Any] | None = None, **extra: Any) -> None:
        self.sim = SimulatedModbusDrives(settings(**extra), port_per_drive=port_per_drive,
                                         **(sim_options or {}))
        self.sim.start()
        self.image = ProcessImage()
        self.faults: list[Fault] = []
        self.driver = ModbusDrives(
            "drives", self.sim.master_settings(), self.image, self.faults.append
        )
        self.cycle = 0

    def var(self, drive: str, role: str) -> Any:
        return self.image[f"drives.{drive}.{role}"]

    def state(self, drive: str) -> S:
        return S(self.var(drive, "state").value)

    def enable(self, on: bool, drives: list[str] = NAMES) -> None:
        for d in drives:
            self.var(d, "enable").set(on)

    def step(self, n: int = 1) -> None:
        """n cycles: answers in, plant step, latch, publish."""
        for _ in range(n):
            now_s = self.cycle * DT_S
            assert self.driver.await_inputs(2.0)
            self.sim.step(DT_S)
            self.driver.read_inputs(now_s)
            self.driver.write_outputs(now_s)
            self.cycle += 1

    def cycle_writes(self, drive: str) -> list[tuple[int, ...]]:
        """Registers written at address 0 (controlword + target) to ``drive``, in order."""
        assert self.driver.await_inputs(2.0)  # the last publish's exchange is in
        return [regs for d, a, regs in self.sim.write_log if d == drive and a == 0]

    def close(self) -> None:
        self.driver.close()
        self.sim.stop()


@pytest.fixture
def rig() -> Iterator[Rig]:
    r = Rig()
    r.driver.open()
    yield r
    r.close()


def _enable_all(rig: Rig) -> None:
    rig.enable(True)
    for _ in range(10):
        rig.step()
        if all(rig.state(d) is S.OPERATION_ENABLED for d in NAMES):
            return
    pytest.fail(f"drives not enabled: {[rig.state(d) for d in NAMES]}")


def test_open_writes_csp_mode(rig: Rig) -> None:
    assert ("winch1", 3, (8,)) in rig.sim.write_log
    assert rig.sim.model("winch3").mode_display == 8


def test_boot_to_operation_enabled_one_controlword_per_cycle(rig: Rig) -> None:
    rig.enable(True)
    rig.step(6)
    words = [regs[0] for regs in rig.cycle_writes("winch2")]
    # NOT_READY -> (drive self-test) SWITCH_ON_DISABLED -> 2 -> 3 -> 4, one word per cycle.
    assert words == [0x0000, 0x0006, 0x0007, 0x000F, 0x000F, 0x000F]
    assert all(rig.state(d) is S.OPERATION_ENABLED for d in NAMES)
    assert rig.var("winch2", "operation_enabled").value is True
    assert rig.var("winch2", "statusword").value & 0x6F == 0x27


def test_exact_registers_of_each_transition(rig: Rig) -> None:
    rig.sim.model("winch1").position_counts = 70000.0  # 0x00011170 = [0x0001, 0x1170]
    rig.step()
    _enable_all(rig)
    # While not enabled, the target written is the actual position (no jump on enable).
    first = rig.cycle_writes("winch1")[1]
    assert first == (0x0006, 0x0001, 0x1170)
    rig.var("winch1", "target_position").set(-2)  # int32 -2 = [0xFFFF, 0xFFFE]
    rig.step()
    assert rig.cycle_writes("winch1")[-1] == (0x000F, 0xFFFF, 0xFFFE)
    # Transition 8 (shutdown) from OPERATION_ENABLED.
    rig.enable(False, ["winch1"])
    rig.step()
    assert rig.cycle_writes("winch1")[-1][0] == 0x0006
    rig.step()
    assert rig.state("winch1") is S.READY_TO_SWITCH_ON
    # Transition 7 is reached by disable voltage via quick stop in safe state.
    assert rig.driver.await_inputs(2.0)
    before = len(rig.sim.write_log)
    rig.driver.enter_safe_state()
    direct = [(d, a, r) for d, a, r in rig.sim.write_log[before:]]
    # Enabled drives get the quick-stop word (0x0002) at once, written on its own.
    assert sorted(d for d, _, _ in direct) == ["winch2", "winch3", "winch4"]
    assert {(a, r) for _, a, r in direct} == {(0, (0x0002,))}
    rig.step(4)
    # Quick stop (11), stop complete -> SWITCH_ON_DISABLED (12), then the axis holds
    # the drive disabled (shutdown: READY_TO_SWITCH_ON, no torque).
    assert all(rig.state(d) in DISABLED for d in NAMES)
    words = [regs[0] for regs in rig.cycle_writes("winch2")[-4:]]
    assert words[:2] == [0x0002, 0x0000] and words[-1] == 0x0006
    # Safe state inhibits re-enabling until enable drops.
    rig.step(3)
    assert rig.state("winch2") in DISABLED
    rig.enable(False)
    rig.step()
    rig.enable(True)
    rig.step(5)
    assert rig.state("winch2") is S.OPERATION_ENABLED


def test_fault_reported_and_reset_on_acknowledge(rig: Rig) -> None:
    _enable_all(rig)
    rig.sim.inject_fault("winch3", 0x2310)
    rig.step(3)
    assert rig.state("winch3") is S.FAULT
    assert rig.var("winch3", "fault").value is True
    assert rig.var("winch3", "error_code").value == 0x2310
    assert "drive_fault" in [f.code for f in rig.faults]
    rig.driver.acknowledge()
    rig.step()
    assert rig.cycle_writes("winch3")[-1][0] == 0x0080  # fault reset (rising bit 7)
    rig.step(6)
    assert rig.state("winch3") is S.OPERATION_ENABLED
    assert rig.var("winch3", "fault").value is False


def test_silent_drive_detected_within_3_cycles_others_quick_stopped(rig: Rig) -> None:
    _enable_all(rig)
    rig.sim.go_silent("winch2")
    detected_at = None
    for k in range(1, 4):
        rig.step()
        if any(f.code == "modbus_timeout" for f in rig.faults):
            detected_at = k
            break
    assert detected_at is not None and detected_at <= 3
    errors = [f for f in rig.faults if f.severity is Severity.ERROR]
    assert len(errors) == 1 and "winch2" in errors[0].message
    assert rig.var("winch2", "fault").value is True
    assert rig.var("winch2", "position_actual").quality is Quality.BAD
    assert rig.var("winch1", "position_actual").quality is Quality.GOOD
    # The PLC reacts to the ERROR fault with the safe state.
    rig.driver.enter_safe_state()
    rig.step(4)
    for d in ("winch1", "winch3", "winch4"):
        assert rig.state(d) in DISABLED
    assert all((d, 0, (0x0002,)) in rig.sim.write_log for d in ("winch1", "winch3", "winch4"))
    assert [f.code for f in rig.faults if f.severity is Severity.ERROR] == ["modbus_timeout"]
    # It answers again: recovery reported, drive latched again.
    rig.sim.go_silent("winch2", False)
    for _ in range(50):
        rig.step()
        if rig.var("winch2", "statusword").quality is Quality.GOOD:
            break
    assert rig.var("winch2", "statusword").quality is Quality.GOOD
    assert "modbus_recovered" in [f.code for f in rig.faults]


def test_exception_response_reported(rig: Rig) -> None:
    rig.step()
    rig.sim.answer_exception("winch4", 4)
    rig.step(3)
    codes = [f.code for f in rig.faults if f.severity is Severity.ERROR]
    assert codes == ["modbus_exception"]
    assert rig.var("winch4", "statusword").quality is Quality.BAD


def test_port_per_drive_and_server_restart() -> None:
    r = Rig(port_per_drive=True)
    try:
        ports = r.sim.ports()
        assert len(set(ports.values())) == 4
        r.driver.open()
        _enable_all(r)
        r.sim.restart("winch1")
        for _ in range(50):
            r.step()
            if (
                r.var("winch1", "statusword").quality is Quality.GOOD
                and r.driver.drives[0].link is not None
                and r.driver.drives[0].link.reconnects >= 1
            ):
                break
        assert r.var("winch1", "statusword").quality is Quality.GOOD
        assert r.driver.drives[0].link is not None and r.driver.drives[0].link.reconnects >= 1
    finally:
        r.close()


def test_positions_follow_targets(rig: Rig) -> None:
    _enable_all(rig)
    for d in NAMES:
        rig.var(d, "target_position").set(1000)
    rig.step(30)
    positions = rig.sim.positions_counts()
    assert positions.dtype.kind == "i" and positions.shape == (4,)
    assert abs(positions - 1000).max() <= 5
    assert abs(rig.var("winch4", "position_actual").value - 1000) <= 5


def test_settings_errors() -> None:
    with pytest.raises(ConfigError, match="must be resolved to a mapping"):
        ModbusDrives(
            "drives",
            {"register_map": "generic_cia402", "drives": {"w": {"device_id": 1}}},
            ProcessImage(),
            lambda f: None,
        )
    bad = load_register_map("generic_cia402")
    del bad["objects"]["controlword"]
    with pytest.raises(ConfigError, match=r"drives.drives.w.register_map: .*0x6040"):
        ModbusDrives(
            "drives", {"register_map": bad, "drives": {"w": {}}}, ProcessImage(), lambda f: None
        )
    names = [v.name for v in ModbusDrives.declare_variables("drives", settings())]
    assert "drives.winch1.target_position" in names and "drives.winch4.error_code" in names
