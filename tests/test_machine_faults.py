"""Faults through the whole stack: injected in the simulators between two ``plc.run``
calls, detected by the drivers or blocks within 3 cycles, the PLC in ERROR (safe state:
drives quick-stopped and disabled), then acknowledge, STOP and start again."""

from __future__ import annotations

import math

import pytest
from machine_rig import CAPSULE_MODBUS, Rig, machine_rig

from runtime.errors import StateError
from runtime.faults import Severity
from runtime.plc import PlcState

DETECT_CYCLES = 3
ADC_DETECT_CYCLES = 12
"""A fault must put the PLC in ERROR within this many cycles of its injection."""

BOOTED_S = 0.3
"""The drives are operation enabled after a few cycles; run this long first."""


def _boot(rig: Rig) -> None:
    rig.plc.run(BOOTED_S)
    assert rig.state() is PlcState.RUN
    assert not rig.errors()
    assert set(rig.drive_states().values()) == {"OPERATION_ENABLED"}


def _assert_resumed(rig: Rig, cycles_before: int, taken: int) -> None:
    """Each plc.run went on where the last one stopped (cycles and PLC time)."""
    assert rig.cycles == cycles_before + taken
    assert math.isclose(rig.plc.time_s, (rig.cycles - 1) * 0.01, abs_tol=1e-9)


def _assert_drives_stopped(rig: Rig, silent: int | None = None) -> None:
    """Every drive that still listens left Operation enabled (quick stop, then
    disabled) and the PLC requests no enable (the master's own latch may already be
    re-armed: it releases once every enable request is down and no drive is faulted)."""
    rig.step(3)
    sims = rig.canopen_drives()
    for node in sims.node_ids:
        if node == silent:
            continue
        state = sims.model(node).state.name
        assert state in {"QUICK_STOP_ACTIVE", "SWITCH_ON_DISABLED", "READY_TO_SWITCH_ON",
                         "FAULT"}, (node, state)
    for winch in ("winch1", "winch2", "winch3", "winch4"):
        assert not bool(rig.value(f"drives.{winch}.enable"))


def _ack_and_restart(rig: Rig) -> None:
    """Operator: acknowledge (ERROR -> STOP), then start again (STOP -> RUN)."""
    rig.plc.command("ack")
    rig.step()
    assert rig.state() is PlcState.STOP
    assert not rig.plc.active_faults()
    rig.plc.command("start")
    rig.step()
    assert rig.state() is PlcState.RUN


def test_silent_drive_trips_the_plc_to_its_safe_state() -> None:
    with machine_rig() as rig:
        _boot(rig)
        before = rig.cycles
        rig.canopen_drives().go_silent(2)
        taken = rig.cycles_until(rig.in_error, DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert rig.codes(Severity.ERROR) & {"pdo_timeout", "heartbeat_lost"}
        assert rig.plc.status()["devices"]["drives"]["drives"]["winch2"]["pdo_lost"]
        _assert_drives_stopped(rig, silent=2)
        # The cable is still cut: start is refused until the faults are acknowledged.
        with pytest.raises(StateError):
            rig.plc.command("start")


def test_lost_heartbeat_trips_the_plc() -> None:
    with machine_rig() as rig:
        _boot(rig)
        before = rig.cycles
        rig.canopen_drives().stop_heartbeat(1)  # PDOs go on, heartbeats stop
        taken = rig.cycles_until(rig.in_error, DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert "heartbeat_lost" in rig.codes(Severity.ERROR)
        assert rig.plc.status()["devices"]["drives"]["drives"]["winch1"]["heartbeat_lost"]
        _assert_drives_stopped(rig)


def test_drive_emcy_trips_then_ack_and_axis_reset_reenable() -> None:
    with machine_rig() as rig:
        _boot(rig)
        before = rig.cycles
        rig.canopen_drives().inject_emcy(3, 0x2310)
        taken = rig.cycles_until(rig.in_error, DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert "EMCY 0x2310" in rig.codes(Severity.ERROR)
        assert rig.drive_states()["winch3"] == "FAULT"
        _assert_drives_stopped(rig)
        _ack_and_restart(rig)
        # The fault reset cleared the drive; the axis leaves its ERROR like MC_Reset
        # (drop enable with no drive in fault), then enables the drives again.
        assert rig.cycles_until(lambda: rig.drive_states()["winch3"] != "FAULT", 5)
        rig.plc.write_variable("cmd.enable", False)
        rig.step(2)
        rig.plc.write_variable("cmd.enable", True)
        assert rig.cycles_until(
            lambda: set(rig.drive_states().values()) == {"OPERATION_ENABLED"}, 20)
        rig.step(20)
        assert rig.state() is PlcState.RUN
        assert not rig.plc.active_faults()


def test_silent_adc_module_trips_then_ack_clears_and_the_machine_runs_again() -> None:
    with machine_rig() as rig:
        _boot(rig)
        before = rig.cycles
        rig.machine.adc_sim.go_silent()
        # The module's inputs turn BAD after stale_after_ms (100 ms = 10 cycles).
        taken = rig.cycles_until(rig.in_error, ADC_DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert "modbus_timeout" in {f.code for f in rig.errors() if f.source == "adc"}
        assert rig.plc.status()["devices"]["adc"]["quality"] == "BAD"
        _assert_drives_stopped(rig)
        rig.machine.adc_sim.go_silent(False)
        rig.step(5)
        assert rig.plc.status()["devices"]["adc"]["quality"] == "GOOD"
        assert rig.state() is PlcState.ERROR  # stays in ERROR until acknowledged
        _ack_and_restart(rig)
        # Nothing left in fault: the axis enables the drives again by itself.
        assert rig.cycles_until(
            lambda: set(rig.drive_states().values()) == {"OPERATION_ENABLED"}, 20)
        rig.step(30)
        assert rig.state() is PlcState.RUN
        assert not rig.plc.active_faults(), [f.as_dict() for f in rig.plc.active_faults()]
        assert bool(rig.value("pose.ok"))


def test_many_saturated_channels_trip_the_plc() -> None:
    with machine_rig() as rig:
        _boot(rig)
        before = rig.cycles
        hook = rig.saturate([0, 4, 6, 12, 18, 20, 24])  # more than max_bad_channels = 3
        taken = rig.cycles_until(rig.in_error, DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert "adc_too_many_bad" in rig.codes(Severity.ERROR)
        assert int(rig.value("sensors.bad_channels")) >= 4
        _assert_drives_stopped(rig)
        rig.plc.tasks[0].input_hooks.remove(hook)
        rig.step(3)
        _ack_and_restart(rig)
        assert rig.cycles_until(
            lambda: set(rig.drive_states().values()) == {"OPERATION_ENABLED"}, 20)
        rig.step(10)
        assert rig.state() is PlcState.RUN
        assert not rig.plc.active_faults()


def test_one_saturated_channel_is_only_a_warning() -> None:
    with machine_rig() as rig:
        _boot(rig)
        rig.saturate([12])
        taken = rig.cycles_until(lambda: "adc_channel_invalid" in rig.codes(Severity.WARNING),
                                 DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        rig.step(30)
        assert rig.state() is PlcState.RUN
        assert not rig.errors(), [f.as_dict() for f in rig.errors()]
        assert int(rig.value("sensors.bad_channels")) == 1
        assert not bool(rig.plc.image["sensors.valid"].value[12])
        assert bool(rig.value("sensors.ok"))
        assert set(rig.drive_states().values()) == {"OPERATION_ENABLED"}
        # The 24 other sensors still localize the magnet.
        assert bool(rig.value("pose.ok"))
        assert abs(float(rig.value("pose.z_mm")) - 40.0) < 1.0


def test_silent_modbus_drive_trips_the_plc() -> None:
    with machine_rig(CAPSULE_MODBUS) as rig:
        _boot(rig)
        before = rig.cycles
        rig.modbus_drives().go_silent("winch4")
        taken = rig.cycles_until(rig.in_error, DETECT_CYCLES)
        assert taken is not None, [f.as_dict() for f in rig.plc.faults]
        _assert_resumed(rig, before, taken)
        assert any(f.source == "drives" for f in rig.errors()), [
            f.as_dict() for f in rig.errors()]
        rig.step(3)
        sims = rig.modbus_drives()
        for winch in ("winch1", "winch2", "winch3"):
            state = sims.model(winch).state.name
            assert state in {"QUICK_STOP_ACTIVE", "SWITCH_ON_DISABLED"}, (winch, state)


def test_operator_stop_then_start_reenables_the_canopen_drives() -> None:
    with machine_rig() as rig:
        _boot(rig)
        rig.plc.command("stop")
        rig.step(3)
        assert rig.state() is PlcState.STOP
        assert not rig.errors()
        assert "OPERATION_ENABLED" not in set(rig.drive_states().values())
        rig.plc.command("start")
        rig.step()
        assert rig.state() is PlcState.RUN
        assert rig.cycles_until(
            lambda: set(rig.drive_states().values()) == {"OPERATION_ENABLED"}, 20)


def test_operator_stop_then_start_reenables_the_modbus_drives() -> None:
    with machine_rig(CAPSULE_MODBUS) as rig:
        _boot(rig)
        rig.plc.command("stop")
        rig.step(3)
        assert rig.state() is PlcState.STOP
        assert "OPERATION_ENABLED" not in set(rig.drive_states().values())
        rig.plc.command("start")
        rig.step()
        assert rig.state() is PlcState.RUN
        assert rig.cycles_until(
            lambda: set(rig.drive_states().values()) == {"OPERATION_ENABLED"}, 20)
        rig.step(10)
        assert rig.state() is PlcState.RUN
        assert not rig.errors(), [f.as_dict() for f in rig.errors()]
