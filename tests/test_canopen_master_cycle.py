"""CANopen master with 4 simulated drives: boot to OPERATION_ENABLED, motion, each fault
detected within 3 cycles, quick stop on enter_safe_state, acknowledge."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from canopen_rig import Rig, rig

from runtime.drivers.cia402.state import Cia402State
from runtime.process_image import Quality
from tools.sim.canopen_drive import SimulatedCanopenDrives

S = Cia402State
OE = S.OPERATION_ENABLED.value


def _enable_all(r: Rig) -> None:
    r.enable()
    r.cycle(5)
    assert r.states() == [OE] * 4


def test_boot_four_drives_one_controlword_per_cycle() -> None:
    with rig(capture=True, positions=[1000, 2000, 3000, 4000]) as (r, cap):
        assert cap is not None
        cap.frames()
        r.enable()
        seen = []
        for _ in range(4):
            r.cycle()
            seen.append(r.states())
        frames = cap.frames()
        for n in range(1, 5):
            words = [int.from_bytes(d[:2], "little") for cid, d in frames if cid == 0x200 + n]
            assert words == [0x06, 0x07, 0x0F, 0x0F]  # exactly one per cycle
        assert seen[0] == [S.SWITCH_ON_DISABLED.value] * 4
        assert seen[3] == [OE] * 4
        assert [bool(r.var(n, "operation_enabled").value) for n in range(1, 5)] == [True] * 4
        assert [r.var(n, "position_actual").value for n in range(1, 5)] == [1000, 2000, 3000, 4000]
        assert r.var(1, "position_actual").quality is Quality.GOOD
        assert r.master.quality is Quality.GOOD
        assert r.faults == []
        # Motion: targets are followed; the true positions are what the master latched.
        for n in range(1, 5):
            r.var(n, "target_position").set(1000 * n + 500)
        r.cycle(3)
        np.testing.assert_array_equal(r.sim.positions_counts(),
                                      [1500, 2500, 3500, 4500])
        assert [r.var(n, "position_actual").value for n in range(1, 5)] == \
            [1500, 2500, 3500, 4500]
        status = r.master.status()
        assert status["drives"]["winch3"]["state"] == "OPERATION_ENABLED"


def test_target_follows_actual_until_enabled() -> None:
    with rig(n_drives=1, positions=[777]) as (r, _):
        r.var(1, "target_position").set(0)
        r.cycle(2)
        assert r.var(1, "target_position").value == 777
        r.enable()
        r.cycle(5)
        assert r.sim.positions_counts().tolist() == [777]


def _detect(r: Rig, code: str, max_cycles: int = 3, await_s: float = 0.1) -> int:
    if code in r.fault_codes():
        return 0
    for k in range(1, max_cycles + 1):
        r.cycle(await_s=await_s)
        if code in r.fault_codes():
            return k
    pytest.fail(f"{code} not reported within {max_cycles} cycles; got {r.fault_codes()}")


def _moving(r: Rig) -> None:
    for n in range(1, 5):
        r.var(n, "target_position").set(int(r.var(n, "target_position").value) + 5000)


def _assert_quick_stopped(r: Rig, nodes: list[int]) -> None:
    """Quick stop (transition 11) first; then, once disabled, the shared supervision
    holds the drive without torque (shutdown: READY TO SWITCH ON) until enable drops."""
    r.master.enter_safe_state()
    seen: dict[int, list[int]] = {n: [] for n in nodes}
    for n in nodes:
        t = r.sim.model(n).last_transition
        seen[n].append(t.number if t is not None else 0)
    for _ in range(6):
        r.cycle(await_s=0.1)
        for n in nodes:
            t = r.sim.model(n).last_transition
            seen[n].append(t.number if t is not None else 0)
    for n in nodes:
        model = r.sim.model(n)
        assert 11 in seen[n], (n, seen[n])
        assert model.state in (S.SWITCH_ON_DISABLED, S.QUICK_STOP_ACTIVE,
                               S.READY_TO_SWITCH_ON), (n, model.state)
        assert model.velocity_counts_s == 0.0


FaultCase = tuple[str, Callable[[SimulatedCanopenDrives], None], list[str]]
CASES: list[FaultCase] = [
    ("heartbeat", lambda s: s.stop_heartbeat(2), ["heartbeat_lost"]),
    ("emcy", lambda s: s.inject_emcy(2, 0x2310), ["EMCY 0x2310", "drive_fault"]),
    ("following_error", lambda s: s.inject_following_error(2),
     ["following_error", "EMCY 0x8611", "drive_fault"]),
    ("silent", lambda s: s.go_silent(2), ["pdo_timeout", "heartbeat_lost"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_fault_detected_within_three_cycles_then_quick_stop(case: FaultCase) -> None:
    _, inject, codes = case
    with rig() as (r, _):
        _enable_all(r)
        _moving(r)
        r.cycle()
        r.master.await_inputs(0.5)  # inject between cycles, after the drives answered
        inject(r.sim)
        injected_at = r.cycles
        for code in codes:
            _detect(r, code, max_cycles=3 - (r.cycles - injected_at))
        assert r.cycles - injected_at <= 3
        assert all(f.source == "drives" for f in r.faults)
        assert bool(r.var(2, "fault").value)
        assert not any(bool(r.var(n, "fault").value) for n in (1, 3, 4))
        if case[0] == "silent":
            assert r.var(2, "position_actual").quality is Quality.BAD
            assert r.master.quality is Quality.BAD
        if case[0] == "emcy":
            assert r.var(2, "error_code").value == 0x2310
        _assert_quick_stopped(r, [1, 3, 4])


def test_silent_drive_is_stale_then_bad() -> None:
    with rig(n_drives=2) as (r, _):
        r.enable()
        r.cycle(5)
        r.master.await_inputs(0.5)  # the answers to the last SYNC are in
        r.sim.go_silent(1)
        r.master.read_inputs(r.now_s)
        assert r.var(1, "position_actual").quality is Quality.GOOD
        r.master.write_outputs(r.now_s)  # drive 1 will not answer this SYNC
        r.now_s += 0.01
        assert not r.master.await_inputs(0.05)
        r.master.read_inputs(r.now_s)
        assert r.var(1, "position_actual").quality is Quality.STALE
        assert r.var(2, "position_actual").quality is Quality.GOOD
        assert r.fault_codes() == []
        r.master.write_outputs(r.now_s)
        r.now_s += 0.01
        r.cycle(await_s=0.05)
        assert r.var(1, "position_actual").quality is Quality.BAD
        assert "pdo_timeout" in r.fault_codes()
        # A lost drive is no longer awaited: the healthy one keeps the cycle going.
        assert r.master.await_inputs(0.5)


def test_refused_enable_detected_within_three_cycles() -> None:
    with rig(drive_extra={"enable_timeout_ms": 20}) as (r, _):
        r.sim.refuse_enable(3)
        r.enable()
        r.cycle(3)  # SOD -> RTSO -> SO; the enable-operation word goes out now
        assert r.states()[2] == S.SWITCHED_ON.value
        _detect(r, "enable_refused")
        assert next(f.message for f in r.faults if f.code == "enable_refused").startswith(
            "drives.winch3: drive stays in SWITCHED_ON")
        assert r.states() == [OE, OE, S.SWITCHED_ON.value, OE]
        _assert_quick_stopped(r, [1, 2, 4])


def test_acknowledge_resets_fault_and_reenables() -> None:
    with rig() as (r, _):
        _enable_all(r)
        r.master.await_inputs(0.5)
        r.sim.inject_emcy(4, 0x4310)
        _detect(r, "EMCY 0x4310")
        r.cycle(2)
        assert r.sim.model(4).state is S.FAULT
        r.master.enter_safe_state()
        r.cycle(3)
        r.master.acknowledge()
        r.cycle(6)
        assert r.states() == [OE] * 4
        assert not bool(r.var(4, "fault").value)
        assert r.var(4, "error_code").value == 0
        assert "EMCY 0x0000" in r.fault_codes()  # the drive's error reset


def test_close_is_idempotent_and_quick_stops() -> None:
    with rig(n_drives=1) as (r, _):
        r.enable()
        r.cycle(5)
        r.master.close()
        r.master.close()
        # close() sent a quick stop; one more SYNC from outside is not needed for the
        # drive to have received it: the RPDO and SYNC went out before the bus closed.
        assert r.sim.model(1).last_transition is not None
        assert r.sim.model(1).last_transition.number == 11


class _AnswerClock:
    """The master's SYNC-age clock, moved by the test (the host's speed cannot make
    a latch look later than the test says)."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _real_clock_cycle(r: Rig, clock: _AnswerClock, gap_s: float) -> None:
    """Latch, publish (SYNC), then ``gap_s`` until the next latch; the simulated drives
    that answer get the real time they need either way (a loaded host is not under
    test)."""
    r.master.read_inputs(r.now_s)
    r.master.write_outputs(r.now_s)
    r.now_s += 0.01
    r.master.wait_for_answers(0.2)
    clock.t += gap_s


def test_real_clock_a_latch_right_after_its_sync_does_not_count_a_missing_tpdo() -> None:
    """The PLC's own late cycle (the next latch comes straight after the SYNC) is not
    the node's miss; a node that stays silent is still missed once latches come in
    time (TPDO_ANSWER_SHARE of the SYNC period after the SYNC)."""
    # A long heartbeat window: this test is about the TPDOs alone.
    with rig(n_drives=2, heartbeat_consumer_ms=2000) as (r, _):
        clock = _AnswerClock()
        r.master.answer_clock = clock
        for _ in range(5):
            _real_clock_cycle(r, clock, 0.01)
        assert r.fault_codes() == []
        r.sim.go_silent(1)
        _real_clock_cycle(r, clock, 0.01)  # the last answers of drive 1 are latched here
        for _ in range(6):  # catching up: every latch straight after its SYNC
            _real_clock_cycle(r, clock, 0.0005)
        assert "pdo_timeout" not in r.fault_codes()
        assert r.var(1, "position_actual").quality is Quality.STALE
        assert r.var(2, "position_actual").quality is Quality.GOOD
        for _ in range(3):
            _real_clock_cycle(r, clock, 0.01)
        assert "pdo_timeout" in r.fault_codes()
        assert r.var(1, "position_actual").quality is Quality.BAD
