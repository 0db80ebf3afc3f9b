"""The one CiA 402 supervision shared by the CANopen master and the Modbus drives."""

from __future__ import annotations

from runtime.drivers.cia402.roles import DriveVariables, declare_drive_variables
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.process_image import ProcessImage

SOD, RTSO, SO, OE, QSA, FAULT = 0x0040, 0x0021, 0x0023, 0x0027, 0x0007, 0x0008
QUICK_STOP, SHUTDOWN, ENABLE_OP = 0x0002, 0x0006, 0x000F


def make() -> tuple[DriveSupervision, DriveVariables]:
    image = ProcessImage()
    for v in declare_drive_variables("d", "x"):
        image.add(v)
    roles = DriveVariables.resolve(image, "d", "x")
    return DriveSupervision("d.x", roles, enable_timeout_cycles=3), roles


def test_safe_state_quick_stops_then_holds_disabled_until_enable_drops() -> None:
    sup, roles = make()
    roles.enable.set(True)
    assert sup.step(OE) == ENABLE_OP
    sup.enter_safe_state()
    assert sup.step(OE) == QUICK_STOP
    assert sup.step(QSA) == QUICK_STOP  # latched while the drive stops
    assert sup.step(SOD) == 0x0000 and not sup.quick_stop  # disabled: released
    assert sup.step(SOD) == SHUTDOWN  # held without torque: enable is inhibited
    assert sup.step(RTSO) == SHUTDOWN
    roles.enable.set(False)
    sup.step(RTSO)
    roles.enable.set(True)
    assert sup.step(RTSO) != SHUTDOWN  # enabling again after the drop


def test_acknowledge_clears_inhibit_and_axis_fault() -> None:
    sup, roles = make()
    roles.enable.set(True)
    sup.step(OE)
    sup.enter_safe_state()
    sup.step(OE)
    sup.step(SOD)
    sup.acknowledge()
    assert not sup.inhibited and not sup.axis_fault
    assert sup.step(SOD) == SHUTDOWN  # the enable sequence starts again at once
    assert sup.step(RTSO) not in (SHUTDOWN, QUICK_STOP)


def test_error_events_latch_the_axis_fault_and_target_follows_until_enabled() -> None:
    sup, roles = make()
    roles.enable.set(True)
    roles.target_position.set(500)
    assert sup.target(42) == 42  # not enabled yet: follow the actual position
    for _ in range(6):
        sup.step(SO)  # the drive refuses OPERATION ENABLED: enable_refused (ERROR)
    events = sup.take_events()
    assert any(e.kind.value == "enable_refused" for e in events)
    assert sup.axis_fault
    sup.step(OE)
    assert sup.target(42) == 500


def test_lost_communication_quick_stops_without_latching() -> None:
    sup, roles = make()
    roles.enable.set(True)
    sup.step(OE)
    assert sup.step(None, comm_lost=True) == QUICK_STOP
    assert not sup.inhibited


def test_a_rising_edge_of_fault_reset_acknowledges_this_drive() -> None:
    sup, roles = make()
    roles.enable.set(True)
    for _ in range(6):
        sup.step(SO)  # enable refused: the axis fault latches
    sup.step(FAULT)  # then faults
    assert sup.axis_fault
    roles.fault_reset.set(True)
    assert sup.step(FAULT) == 0x0080  # acknowledged: a fault reset (bit 7) goes out
    assert not sup.axis_fault
    sup.axis_fault = True
    sup.step(FAULT)
    assert sup.axis_fault  # held TRUE is no new edge
    roles.fault_reset.set(False)
    sup.step(FAULT)
    roles.fault_reset.set(True)
    sup.step(FAULT)
    assert not sup.axis_fault


def test_a_drive_owned_by_an_axis_reports_its_own_faults_as_warnings() -> None:
    from runtime.faults import Severity

    for owner in (None, "winch1"):
        sup, roles = make()
        if owner is not None:
            sup.hand_faults_to_axis(owner)
        roles.enable.set(True)
        sup.step(OE)
        sup.step(OE | 0x2000)  # the drive's following error bit (csp)
        sup.step(FAULT)
        roles.fault_reset.set(True)  # a fault reset the drive does not obey
        for _ in range(10):
            sup.step(FAULT)
        events = {e.kind.value: e for e in sup.take_events()}
        assert set(events) >= {"following_error", "drive_fault", "fault_reset_failed"}
        expected = Severity.ERROR if owner is None else Severity.WARNING
        assert {e.severity for e in events.values()} == {expected}
        assert sup.axis_fault is (owner is None)
        if owner is not None:
            assert "axis winch1 in ErrorStop" in events["drive_fault"].message


def test_an_owned_drive_that_refuses_enable_is_still_an_error() -> None:
    from runtime.faults import Severity

    sup, roles = make()
    sup.hand_faults_to_axis("winch1")
    roles.enable.set(True)
    for _ in range(6):
        sup.step(SO)
    events = sup.take_events()
    assert [e.severity for e in events if e.kind.value == "enable_refused"] == [
        Severity.ERROR]
    assert sup.axis_fault
