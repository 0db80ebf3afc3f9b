"""Malformed and unsolicited CAN frames: counted per node, reported once as a WARNING,
never taken for data or for a sign of life; the master keeps running (issue 13 item 7).
Frames are injected on python-can's virtual bus beside the master and the simulated
drives; the receive thread is waited for with a bounded poll (no timing asserted)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable

import can
from canopen_rig import Capture, Rig, rig
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from runtime.faults import Severity

POLL_S = 5.0


def send(cap: Capture, can_id: int, data: bytes) -> None:
    cap.bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))


def malformed(r: Rig, node: str = "winch1") -> dict[str, int]:
    counts: dict[str, int] = r.master.status()["drives"][node]["malformed_frames"]
    return counts


def wait_for(predicate: Callable[[], bool]) -> bool:
    """Bounded wait for the receive thread (real time, never asserted as a duration)."""
    deadline = time.monotonic() + POLL_S
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


def warnings(r: Rig) -> list[str]:
    return [f.code for f in r.faults if f.code == "malformed_frames"
            and f.severity is Severity.WARNING]


def test_short_emcy_is_counted_and_reported_once_not_dropped_silently() -> None:
    with rig(n_drives=2, capture=True) as (r, cap):
        assert cap is not None
        r.enable()
        r.cycle(10)
        for data in (b"", b"\x10", b"\x10\x23"):
            send(cap, 0x081, data)
        assert wait_for(lambda: malformed(r).get("emcy_too_short") == 3)
        r.cycle(3)
        assert warnings(r) == ["malformed_frames"]
        assert not any(f.code.startswith("EMCY") for f in r.faults)
        send(cap, 0x081, b"")
        assert wait_for(lambda: malformed(r).get("emcy_too_short") == 4)
        r.cycle(2)
        assert warnings(r) == ["malformed_frames"]  # once, until acknowledged
        assert r.master.stats.errors >= 4
        assert not [f for f in r.faults if f.severity is Severity.ERROR]
        assert set(r.states()) == {r.states()[0]}  # both drives still in one state
        assert malformed(r, "winch2") == {}
        r.master.acknowledge()
        send(cap, 0x081, b"\x00")
        assert wait_for(lambda: malformed(r).get("emcy_too_short") == 5)
        r.cycle(2)
        assert warnings(r) == ["malformed_frames"] * 2  # new ones after the acknowledge


def test_unsolicited_sdo_responses_are_dropped_not_queued() -> None:
    with rig(n_drives=1, capture=True) as (r, cap):
        assert cap is not None
        r.cycle(2)
        sdo = r.master._links[0].sdo
        assert sdo is not None
        for k in range(3000):
            send(cap, 0x581, bytes((0x43, 0x41, 0x60, 0, k & 0xFF, 0, 0, 0)))
        assert wait_for(lambda: malformed(r).get("sdo_unsolicited") == 3000)
        assert sdo.responses.qsize() == 0
        r.cycle(2)
        # A real transfer afterwards gets its own answer, not a stale one.
        sw = int.from_bytes(r.master.sdo_upload(1, 0x6041, 0), "little")
        assert sw == r.sim.model(1).statusword()
        assert warnings(r) == ["malformed_frames"]


def test_heartbeats_of_wrong_length_or_state_are_no_sign_of_life() -> None:
    with rig(n_drives=1, capture=True, heartbeat_consumer_ms=30) as (r, cap):
        assert cap is not None
        r.cycle(3)
        r.sim.stop_heartbeat(1)
        for _ in range(8):
            send(cap, 0x701, b"")            # DLC 0
            send(cap, 0x701, b"\x05\x00")    # DLC 2
            send(cap, 0x701, b"\x33")        # no NMT state
            r.cycle()
        assert wait_for(lambda: sum(malformed(r).values()) == 24)
        r.cycle()
        assert "heartbeat_lost" in r.fault_codes()
        counts = malformed(r)
        assert counts == {"heartbeat_length": 16, "heartbeat_state": 8}


def test_short_tpdo_is_counted_and_not_latched() -> None:
    with rig(n_drives=1, capture=True) as (r, cap):
        assert cap is not None
        r.cycle(3)
        before = int(r.var(1, "statusword").value)
        send(cap, 0x181, b"\xff\xff")  # statusword only: 2 of 6 bytes
        assert wait_for(lambda: malformed(r).get("pdo_length") == 1)
        r.cycle(1)
        assert int(r.var(1, "statusword").value) == before
        assert warnings(r) == ["malformed_frames"]


FRAME_IDS = st.one_of(
    st.integers(0x081, 0x0FF),   # EMCY (0x080 is SYNC, which the drives answer)
    st.integers(0x181, 0x1FF),   # TPDO1
    st.integers(0x581, 0x5FF),   # SDO responses
    st.integers(0x701, 0x77F),   # heartbeats
)
FRAMES = st.lists(st.tuples(FRAME_IDS, st.binary(max_size=8)), max_size=12)


def test_fuzz_frame_handlers_never_raise_and_the_master_keeps_cycling() -> None:
    with rig(n_drives=2, capture=True, heartbeat_consumer_ms=0) as (r, cap):
        assert cap is not None
        r.cycle(3)

        @settings(max_examples=120, deadline=None,
                  suppress_health_check=[HealthCheck.too_slow])
        @given(frames=FRAMES)
        def run(frames: list[tuple[int, bytes]]) -> None:
            for can_id, data in frames:
                send(cap, can_id, data)
            r.cycle(2)
            status = r.master.status()
            json.dumps(status)  # the status stays JSON for the HMI
            for name in ("winch1", "winch2"):
                assert all(v >= 0 for v in status["drives"][name]["malformed_frames"].values())
                assert len(status["drives"][name]["emcy_history"]) <= 16

        run()
        # Afterwards the bus still works: an SDO transfer and the cyclic exchange.
        assert int.from_bytes(r.master.sdo_upload(2, 0x1000, 0), "little") & 0xFFFF == 402
        # A handler that raised would have stopped canopen's receive thread: the TPDOs
        # owed for each SYNC would no longer come in.
        r.cycle(1)
        assert r.master.await_inputs(2.0)
