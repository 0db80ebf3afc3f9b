"""Profile position (CiA 402 mode 1) and profile velocity (mode 3) of the simulated
drive: the set-point handshake, change immediately or buffered, relative targets,
halt, the ramps and the exact arrival; on the model, then on the wire (SDO writes and
SYNCs through the CANopen master, the statusword in its TPDO)."""

from __future__ import annotations

import itertools

from canopen_rig import rig

from runtime.drivers.cia402.state import Cia402State
from tools.sim.drive_model import Cia402DriveModel
from tools.sim.drive_profiles import PP_MODE, PV_MODE, ProfileParameters

DT_S = 0.01
ENABLE = 0x000F
NEW = 1 << 4
IMMEDIATE = 1 << 5
RELATIVE = 1 << 6
HALT = 1 << 8
REACHED, ACK = 1 << 10, 1 << 12
V, A, D = 100_000.0, 1_000_000.0, 500_000.0


def enabled(mode: int, position: float = 0.0) -> Cia402DriveModel:
    drive = Cia402DriveModel(position_counts=position)
    drive.profile.__dict__.update(ProfileParameters(V, 200_000.0, A, D).__dict__)
    drive.advance(DT_S)
    for word in (0x0006, 0x0007, ENABLE):
        drive.apply_controlword(word)
        drive.advance(DT_S)
    drive.set_mode(mode)
    assert drive.state is Cia402State.OPERATION_ENABLED and drive.mode_display == mode
    return drive


def set_point(drive: Cia402DriveModel, target: int, bits: int = IMMEDIATE) -> None:
    """The handshake: target and bit 4 rising, acknowledged, bit 4 back to 0."""
    drive.set_target(target)
    drive.apply_controlword(ENABLE | NEW | bits)
    assert drive.statusword() & ACK
    drive.apply_controlword(ENABLE | bits)


def run(drive: Cia402DriveModel, cycles: int) -> list[float]:
    velocities = []
    for _ in range(cycles):
        drive.advance(DT_S)
        velocities.append(drive.velocity_counts_s)
    return velocities


def within_ramps(velocities: list[float]) -> bool:
    steps = [abs(b - a) for a, b in itertools.pairwise([0.0, *velocities])]
    return max(abs(v) for v in velocities) <= V and max(steps) <= A * DT_S + 1e-6


def test_a_set_point_is_acknowledged_and_reached_on_the_count() -> None:
    drive = enabled(PP_MODE)
    assert drive.statusword() & (REACHED | ACK) == REACHED  # standing, no set-point
    set_point(drive, 50_000)
    assert not drive.statusword() & ACK  # bit 4 fell: the buffer is free again
    velocities = run(drive, 100)
    assert drive.position_counts == 50_000 and drive.velocity_counts_s == 0.0
    assert drive.statusword() & REACHED
    assert max(velocities) == V and within_ramps(velocities)
    # The deceleration stays at 0x6084 until the last period, which ends on the count.
    assert all(b - a >= -D * DT_S - 1e-6 for a, b in itertools.pairwise(velocities[:-1]))
    assert not run(drive, 1)[0]


def test_change_immediately_turns_to_the_new_target_without_a_stop() -> None:
    drive = enabled(PP_MODE)
    set_point(drive, 200_000)
    first = run(drive, 60)
    assert first[-1] == V
    set_point(drive, 20_000)  # behind the drive: it brakes at 0x6084 and comes back
    velocities = run(drive, 200)
    assert drive.position_counts == 20_000
    steps = [abs(b - a) for a, b in itertools.pairwise([first[-1], *velocities])]
    assert max(steps) <= max(A, D) * DT_S + 1e-6


def test_a_buffered_set_point_waits_for_the_running_one() -> None:
    drive = enabled(PP_MODE)
    set_point(drive, 30_000, bits=0)
    run(drive, 5)
    drive.set_target(60_000)
    drive.apply_controlword(ENABLE | NEW)
    drive.apply_controlword(ENABLE)
    assert drive.statusword() & ACK  # buffered: the buffer is full
    positions = []
    for _ in range(300):
        drive.advance(DT_S)
        positions.append(drive.position_counts)
    assert 30_000 in positions  # it passed through the first target ...
    assert drive.position_counts == 60_000  # ... and went on to the second
    assert not drive.statusword() & ACK and drive.statusword() & REACHED


def test_a_relative_set_point_adds_to_the_last_target() -> None:
    drive = enabled(PP_MODE, position=1_000.0)
    set_point(drive, 5_000, bits=IMMEDIATE | RELATIVE)
    run(drive, 100)
    assert drive.position_counts == 6_000


def test_halt_stops_at_the_deceleration_and_release_goes_on() -> None:
    drive = enabled(PP_MODE)
    set_point(drive, 300_000)
    run(drive, 50)
    drive.apply_controlword(ENABLE | IMMEDIATE | HALT)
    velocities = run(drive, 40)
    assert velocities[-1] == 0.0 and drive.statusword() & REACHED
    steps = [b - a for a, b in itertools.pairwise(velocities)]
    assert min(steps) >= -D * DT_S - 1e-6
    drive.apply_controlword(ENABLE | IMMEDIATE)
    run(drive, 400)
    assert drive.position_counts == 300_000


def test_profile_velocity_ramps_to_the_target_velocity_and_halts() -> None:
    drive = enabled(PV_MODE)
    drive.set_target_velocity(80_000)
    velocities = run(drive, 20)
    assert velocities[-1] == 80_000.0 and drive.statusword() & REACHED
    assert max(b - a for a, b in itertools.pairwise([0.0, *velocities])) <= A * DT_S
    drive.set_target_velocity(500_000)  # beyond 0x607F: limited to it
    run(drive, 40)
    assert drive.velocity_counts_s == 200_000.0
    drive.apply_controlword(ENABLE | HALT)
    velocities = run(drive, 60)
    assert velocities[-1] == 0.0 and drive.statusword() & (REACHED | ACK) == REACHED | ACK
    assert min(b - a for a, b in itertools.pairwise(velocities)) >= -D * DT_S - 1e-6


def test_profile_position_on_the_wire_through_the_master() -> None:
    with rig(n_drives=1) as (bus, _):
        bus.enable()
        for _ in range(30):
            bus.cycle()
            if bus.states() == [Cia402State.OPERATION_ENABLED.value]:
                break
        master, node = bus.master, 1

        def write(index: int, sub: int, value: int, size: int) -> None:
            master.sdo_download(node, index, sub, value.to_bytes(size, "little",
                                                                  signed=True))

        write(0x6081, 0, 100_000, 4)
        write(0x6083, 0, 1_000_000, 4)
        write(0x6084, 0, 500_000, 4)
        write(0x6060, 0, PP_MODE, 1)
        bus.cycle(2)
        assert int.from_bytes(master.sdo_upload(node, 0x6061, 0), "little") == PP_MODE
        write(0x607A, 0, 40_000, 4)
        write(0x6040, 0, ENABLE | NEW | IMMEDIATE, 2)
        acknowledged = int.from_bytes(master.sdo_upload(node, 0x6041, 0), "little")
        assert acknowledged & ACK and not acknowledged & REACHED
        # The master's next RPDO carries its own controlword, bit 4 low: the drive
        # frees its set-point buffer and runs to the target.
        bus.cycle(2)
        assert not int(bus.var(node, "statusword").value) & (ACK | REACHED)
        for _ in range(200):
            bus.cycle()
            if int(bus.var(node, "statusword").value) & REACHED:
                break
        assert int(bus.var(node, "position_actual").value) == 40_000
        assert not int(bus.var(node, "statusword").value) & ACK
