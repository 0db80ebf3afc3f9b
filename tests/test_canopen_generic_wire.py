"""Any CANopen node at the wire level: PDOs mapped to variables, identity check, optional
nodes that boot late, the master's heartbeat, EMCY history (virtual bus, virtual clock)."""

from __future__ import annotations

import struct
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import can
from canopen.objectdictionary import datatypes
from canopen_rig import Capture, unique_channel

from runtime.drivers.canopen.master import CanopenMaster
from runtime.drivers.canopen.pdo_mapping import PdoDirection, PdoEntry, PdoLayout
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality
from tools.sim.canopen_drive import DEFAULT_EDS, SimulatedCanopenDrives

VENDOR_EDS = Path(__file__).resolve().parents[1] / "io_config" / "eds" / "nm_s200.eds"
PERIOD_S = 0.01


def h(text: str) -> bytes:
    return bytes.fromhex(text)


class Bench:
    """A master, its image and faults, cycled on the virtual clock."""

    def __init__(self, master: CanopenMaster, image: ProcessImage, faults: list[Fault]) -> None:
        self.master, self.image, self.faults = master, image, faults
        self.now_s = 0.0

    def cycle(self, n: int = 1) -> None:
        for _ in range(n):
            self.master.await_inputs(0.5)
            self.master.read_inputs(self.now_s)
            self.master.write_outputs(self.now_s)
            self.now_s += PERIOD_S

    def codes(self, severity: Severity | None = None) -> list[str]:
        return [f.code for f in self.faults if severity is None or f.severity is severity]


@contextmanager
def bench(settings: dict[str, Any], sim_nodes: dict[str, int], eds: Path = DEFAULT_EDS,
          capture: bool = True) -> Iterator[tuple[Bench, SimulatedCanopenDrives, Capture]]:
    image = ProcessImage()
    for v in CanopenMaster.declare_variables("bus", settings):
        image.add(v)
    faults: list[Fault] = []
    cap = Capture(settings["channel"])
    sim = SimulatedCanopenDrives(sim_nodes, eds=eds, channel=settings["channel"])
    master = CanopenMaster("bus", settings, image, faults.append)
    try:
        sim.start()
        master.open()
        yield Bench(master, image, faults), sim, cap
    finally:
        master.close()
        sim.stop()
        cap.close()


def node_settings(**node: Any) -> dict[str, Any]:
    return {"interface": "virtual", "channel": unique_channel(), "heartbeat_consumer_ms": 0,
            "nodes": {"io": {"node_id": 1, "eds": str(DEFAULT_EDS), **node}}}


def test_profile_none_node_pdos_carry_variables_both_ways() -> None:
    settings = node_settings(
        rpdos=[{"objects": [{"object": "Controlword", "variable": "cw"},
                            {"object": 0x607A, "variable": "target"}]}],
        tpdos=[{"objects": [{"object": 0x6041, "variable": "sw"}, "Position actual value"]},
               {"objects": [0x606C], "transmission_type": 255, "inhibit_time_ms": 2.0,
                "event_timer_ms": 50}])
    with bench(settings, {"io": 1}) as (b, sim, cap):
        frames = cap.frames()
        sdo = [d for cid, d in frames if cid == 0x601]
        # TPDO2: event-driven, inhibit 2 ms = 20 x 100 us, event timer 50 ms, then enabled.
        tpdo2 = [d for d in sdo if d[1:3] in (h("01 18"), h("01 1a"))]
        assert tpdo2 == [h(x) for x in (
            "23 01 18 01 81 02 00 80", "2f 01 18 02 ff 00 00 00", "2f 01 1a 00 00 00 00 00",
            "23 01 1a 01 20 00 6c 60", "2f 01 1a 00 01 00 00 00", "2b 01 18 03 14 00 00 00",
            "2b 01 18 05 32 00 00 00", "23 01 18 01 81 02 00 00")]
        assert not any(d[1:3] == h("60 60") for d in sdo)  # no CiA 402 mode write
        b.image["bus.io.cw"].set(0x06)
        b.image["bus.io.target"].set(-2)
        b.cycle(3)
        frames = cap.frames()
        assert (0x201, h("06 00 fe ff ff ff")) in frames
        sw = b.image["bus.io.sw"]
        pos = b.image["bus.io.position_actual_value"]
        assert sw.quality is Quality.GOOD and int(sw.value) == sim.model(1).statusword()
        assert pos.iec_type.value == "DINT" and pos.quality is Quality.GOOD
        assert not b.codes(Severity.ERROR)
        status = b.master.status()["nodes"]["io"]
        assert status["profile"] == "none" and status["node_state"] == "operational"


def test_vendor_drive_tpdo2_velocity_and_torque_frame_layout() -> None:
    channel = unique_channel()
    settings = {"interface": "virtual", "channel": channel, "heartbeat_consumer_ms": 0,
                "drives": {"ax": {"node_id": 3, "eds": str(VENDOR_EDS), "tpdos": [
                    {"objects": ["Status Word", "Actual Position"]},
                    {"objects": [{"object": 0x606C, "variable": "velocity"},
                                 {"object": 0x6077, "variable": "torque"}]}]}}}
    with bench(settings, {"ax": 3}, eds=VENDOR_EDS) as (b, _sim, cap):
        sdo = [d for cid, d in cap.frames() if cid == 0x603]
        # Identity first: device type, then vendor-ID and product code of the EDS.
        assert sdo[:3] == [h("40 00 10 00 00 00 00 00"), h("40 18 10 01 00 00 00 00"),
                           h("40 18 10 02 00 00 00 00")]
        assert h("23 01 1a 01 20 00 6c 60") in sdo and h("23 01 1a 02 10 00 77 60") in sdo
        # The vendor's TPDO3/TPDO4 and RPDO2..4 defaults are switched off.
        assert h("23 02 18 01 83 03 00 80") in sdo and h("23 03 14 01 03 05 00 80") in sdo
        b.image["bus.ax.enable"].set(True)
        for _ in range(30):
            b.cycle()
            if bool(b.image["bus.ax.operation_enabled"].value):
                break
        assert bool(b.image["bus.ax.operation_enabled"].value)
        start = int(b.image["bus.ax.position_actual"].value)
        b.image["bus.ax.target_position"].set(start + 3000)
        b.cycle(1)
        cap.frames()
        b.cycle(2)  # the second cycle's await makes sure the first SYNC's TPDOs are in
        frames = [d for cid, d in cap.frames() if cid == 0x283]
        assert len(frames) == 2 and all(len(f) == 6 for f in frames)
        velocity, torque = struct.unpack("<ih", frames[-1])
        assert velocity != 0 and torque != 0
        assert int(b.image["bus.ax.velocity"].value) == velocity
        assert int(b.image["bus.ax.torque"].value) == torque
        assert b.image["bus.ax.velocity"].quality is Quality.GOOD


def test_wrong_device_is_a_fault_and_stays_unconfigured() -> None:
    settings = node_settings(tpdos=[{"objects": [0x6041]}],
                             identity={"vendor_id": 0x1234, "serial": 1})
    with bench(settings, {"io": 1}) as (b, _, cap):
        sdo = [d for cid, d in cap.frames() if cid == 0x601]
        b.cycle(2)
        frames = cap.frames()
    assert next(f for f in b.faults if f.code == "wrong_device").severity is Severity.ERROR
    msg = next(f.message for f in b.faults if f.code == "wrong_device")
    assert "vendor_id 0x1018sub1 is 0x00000000, expected 0x00001234" in msg
    assert "serial" not in msg  # the serial matched
    assert all(d[0] == 0x40 for d in sdo)  # only uploads: nothing was written
    assert (0, h("01 01")) not in frames  # never started
    assert b.master.status()["nodes"]["io"]["node_state"] == "wrong_device"
    assert b.image["bus.io.statusword"].quality is Quality.BAD


def test_optional_node_missing_at_boot_is_configured_when_it_boots() -> None:
    channel = unique_channel()
    settings = {"interface": "virtual", "channel": channel, "heartbeat_consumer_ms": 30,
                "boot_timeout_ms": 100,
                "drives": {"a": {"node_id": 1, "eds": str(DEFAULT_EDS)}},
                "nodes": {"late": {"node_id": 2, "eds": str(DEFAULT_EDS), "mandatory": False,
                                   "tpdos": [{"objects": [0x6041]}]}}}
    with bench(settings, {"a": 1}) as (b, _, _cap):
        assert b.codes() == ["node_missing"] and b.faults[0].severity is Severity.WARNING
        b.cycle(5)
        assert b.master.quality is Quality.GOOD  # an absent optional node does not count
        assert b.image["bus.late.statusword"].quality is Quality.BAD
        late = SimulatedCanopenDrives({"late": 2}, channel=channel)
        late.start()  # power-on boot-up frame
        try:
            for _ in range(200):
                b.cycle()
                if b.master.status()["nodes"]["late"]["node_state"] == "operational":
                    break
            b.cycle(3)
            assert "node_configured" in b.codes(Severity.INFO)
            assert b.image["bus.late.statusword"].quality is Quality.GOOD
            assert not b.codes(Severity.ERROR), [f.message for f in b.faults]
        finally:
            b.master.close()
            late.stop()


def test_master_heartbeat_producer_and_emcy_history() -> None:
    settings = node_settings(tpdos=[{"objects": [0x6041]}])
    settings.update(heartbeat_producer_ms=20, master_node_id=0x70)
    with bench(settings, {"io": 1}) as (b, sim, cap):
        cap.frames()
        b.cycle(6)
        beats = [d for cid, d in cap.frames() if cid == 0x770]
        assert beats == [h("05")] * 3  # every 20 ms at 10 ms cycles
        sim.inject_emcy(1, 0x2310)
        b.cycle(3)
        history = b.master.status()["nodes"]["io"]["emcy_history"]
        assert [e["error_code"] for e in history] == ["0x2310"]
        assert history[0]["class"] == "continuous over-current"


def test_float_entries_pack_as_ieee754() -> None:
    layout = PdoLayout(PdoDirection.TPDO, 1, 0x181, (
        PdoEntry(0x6401, 1, 16, True, "ai", datatypes.INTEGER16),
        PdoEntry(0x2000, 0, 32, False, "f", datatypes.REAL32)))
    data = layout.pack([-3, 1.5])
    assert data == h("fd ff") + struct.pack("<f", 1.5)
    assert layout.unpack(data) == [-3, 1.5]


def test_bus_frames_on_an_unknown_node_are_ignored() -> None:
    settings = node_settings(tpdos=[{"objects": [0x6041]}])
    with bench(settings, {"io": 1}) as (b, _, cap):
        cap.bus.send(can.Message(arbitration_id=0x705, data=b"\x05", is_extended_id=False))
        cap.bus.send(can.Message(arbitration_id=0x085, data=b"\x00", is_extended_id=False))
        b.cycle(2)
        assert not b.faults
