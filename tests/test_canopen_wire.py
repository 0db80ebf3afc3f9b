"""CANopen master at the wire level: exact bytes of the boot/SDO sequence, RPDO, SYNC, TPDO."""

from __future__ import annotations

import pytest
from canopen_rig import rig, settings_for, unique_channel

from runtime.drivers.canopen.emcy import decode_emcy, encode_emcy, error_code_name
from runtime.drivers.canopen.master import CanopenMaster
from runtime.drivers.canopen.object_dictionary import load_eds, resolve_object
from runtime.drivers.canopen.pdo_mapping import PdoDirection, build_layout
from runtime.errors import ConfigError, DriverError
from runtime.process_image import ProcessImage
from tools.sim.canopen_drive import DEFAULT_EDS


def h(text: str) -> bytes:
    return bytes.fromhex(text)


# Every SDO request the master sends to node 1 while configuring it, in order, and the
# expedited download encodings: 2F = 1 byte, 2B = 2 bytes, 23 = 4 bytes.
EXPECTED_SDO_NODE1 = [
    "40 00 10 00 00 00 00 00",  # upload device type 0x1000
    "40 18 10 01 00 00 00 00",  # upload vendor-ID 0x1018.1 (EDS VendorNumber)
    "40 18 10 02 00 00 00 00",  # upload product code 0x1018.2 (EDS ProductNumber)
    "2b 17 10 00 0a 00 00 00",  # 0x1017 producer heartbeat = 10 ms
    "23 05 10 00 80 00 00 00",  # 0x1005 SYNC COB-ID = 0x80
    "23 06 10 00 10 27 00 00",  # 0x1006 cycle period = 10000 us
    "23 01 14 01 01 03 00 80",  # RPDO2 disabled (unused)
    "23 01 18 01 81 02 00 80",  # TPDO2 disabled (unused)
    "23 00 14 01 01 02 00 80",  # RPDO1 disable
    "2f 00 14 02 01 00 00 00",  # RPDO1 transmission type 1
    "2f 00 16 00 00 00 00 00",  # RPDO1 clear mapping
    "23 00 16 01 10 00 40 60",  # RPDO1 entry 1 = 0x6040, 16 bits
    "23 00 16 02 20 00 7a 60",  # RPDO1 entry 2 = 0x607A, 32 bits
    "2f 00 16 00 02 00 00 00",  # RPDO1 count 2
    "23 00 14 01 01 02 00 00",  # RPDO1 enable, COB-ID 0x201
    "23 00 18 01 81 01 00 80",  # TPDO1 disable
    "2f 00 18 02 01 00 00 00",  # TPDO1 transmission type 1 (every SYNC)
    "2f 00 1a 00 00 00 00 00",
    "23 00 1a 01 10 00 41 60",  # TPDO1 entry 1 = 0x6041, 16 bits
    "23 00 1a 02 20 00 64 60",  # TPDO1 entry 2 = 0x6064, 32 bits
    "2f 00 1a 00 02 00 00 00",
    "2b 00 18 05 00 00 00 00",  # TPDO1 event timer off
    "23 00 18 01 81 01 00 00",  # TPDO1 enable, COB-ID 0x181
    "2f 60 60 00 08 00 00 00",  # 0x6060 modes of operation = 8 (CSP)
    "2f c2 60 01 01 00 00 00",  # 0x60C2 interpolation period 1 x 10^-2 s
    "2f c2 60 02 fe 00 00 00",
]


def test_boot_and_sdo_configuration_sequence_bytes() -> None:
    with rig(n_drives=2, capture=True) as (_, cap):
        assert cap is not None
        frames = cap.frames()
    ids = [cid for cid, _ in frames]
    # NMT reset-node to each node before anything else the master sends.
    nmt = [(cid, d) for cid, d in frames if cid == 0]
    assert nmt[:2] == [(0, h("81 01")), (0, h("81 02"))]
    assert nmt[2:] == [(0, h("01 01")), (0, h("01 02"))]
    first_sdo = ids.index(0x601)
    assert ids.index(0x702) < first_sdo and frames[ids.index(0x702)][1] == h("00")
    sdo1 = [d for cid, d in frames if cid == 0x601]
    assert sdo1 == [h(x) for x in EXPECTED_SDO_NODE1]
    sdo2 = [d for cid, d in frames if cid == 0x602]
    assert sdo2[14] == h("23 00 14 01 02 02 00 00")  # node 2's RPDO1 is 0x202
    # Every request was answered (no abort 0x80).
    answers = [d for cid, d in frames if cid == 0x581]
    assert len(answers) == len(EXPECTED_SDO_NODE1)
    assert all(a[0] in (0x43, 0x4B, 0x4F, 0x60) for a in answers)
    # NMT start after the configuration, then the priming SYNC.
    start = frames.index((0, h("01 01")))
    assert start > max(k for k, (cid, _) in enumerate(frames) if cid == 0x602)
    assert (0x080, b"") in frames[start:]


def test_rpdo_sync_tpdo_bytes_during_enable() -> None:
    with rig(n_drives=1, capture=True, positions=[0x01020304]) as (r, cap):
        assert cap is not None
        cap.frames()
        r.enable()
        r.cycle(5)
        frames = cap.frames()
        r.var(1, "target_position").set(0x01020304 + 0x10)
        r.cycle(2)
        moved = cap.frames()
    rpdo = [d for cid, d in frames if cid == 0x201]
    # Controlword 0x0006, 0x0007, 0x000F, then held; target = actual while enabling.
    assert rpdo == [h("06 00 04 03 02 01"), h("07 00 04 03 02 01")] + \
        [h("0f 00 04 03 02 01")] * 3
    order = [cid for cid, _ in frames if cid in (0x201, 0x080)]
    assert order == [0x201, 0x080] * 5  # RPDO then SYNC, every cycle
    tpdo = [d for cid, d in frames if cid == 0x181]
    # Statusword RTSO 0x0221, SO 0x0233, OE 0x1637 (remote, voltage, target followed).
    assert tpdo[:3] == [h("21 02 04 03 02 01"), h("33 02 04 03 02 01"),
                        h("37 16 04 03 02 01")]
    assert next(d for cid, d in moved if cid == 0x201) == h("0f 00 14 03 02 01")
    assert [d for cid, d in moved if cid == 0x181][-1][2:] == h("14 03 02 01")


def test_emcy_decoding_and_names() -> None:
    data = encode_emcy(0x8611, 0x21, b"\x01\x02")
    assert data == h("11 86 21 01 02 00 00 00")
    msg = decode_emcy(3, data)
    assert msg is not None
    assert (msg.node_id, msg.error_code, msg.error_register) == (3, 0x8611, 0x21)
    assert msg.manufacturer == h("01 02 00 00 00")
    assert msg.class_name == "following error"
    assert error_code_name(0x2311) == "continuous over-current"  # by 0x2310
    assert error_code_name(0x4321) == "temperature"
    assert error_code_name(0x0000) == "error reset or no error"
    assert decode_emcy(1, b"\x00") is None


def test_pdo_layout_pack_unpack_and_eds_checks() -> None:
    od = load_eds(DEFAULT_EDS, 5)
    layout = build_layout(od, 5, PdoDirection.TPDO, 1, ["Statusword", "0x6064", 0x6061])
    assert layout.cob_id == 0x185 and layout.size_bytes == 7
    data = layout.pack([0x1637, -2, 8])
    assert data == h("37 16 fe ff ff ff 08")
    assert layout.unpack(data) == [0x1637, -2, 8]
    with pytest.raises(ValueError, match="expected 7 data bytes, found 6"):
        layout.unpack(data[:6])
    assert resolve_object(od, "Software position limit.Max position limit", 5).subindex == 2
    assert resolve_object(od, "0x607D.1", 5).subindex == 1
    with pytest.raises(DriverError, match=r"node 5: RPDO1 entry 2: 0x6065sub0 .* not PDO-mappable"):
        build_layout(od, 5, PdoDirection.RPDO, 1, [0x6040, 0x6065])
    with pytest.raises(DriverError, match="node 5: object '0x6077' is not in the EDS"):
        build_layout(od, 5, PdoDirection.TPDO, 1, ["0x6077"])
    with pytest.raises(DriverError, match=r"RPDO1 entry 1: 0x6041sub0 .* an RPDO needs a writable"):
        build_layout(od, 5, PdoDirection.RPDO, 1, [0x6041])
    with pytest.raises(DriverError, match="more than 64"):
        build_layout(od, 5, PdoDirection.TPDO, 1, [0x6064, 0x606C, 0x6041])
    with pytest.raises(DriverError,
                       match="node 5: TPDO3 needs 0x1802sub1, which the EDS does not have"):
        build_layout(od, 5, PdoDirection.TPDO, 3, [0x6041])


def _master(settings: dict[str, object]) -> CanopenMaster:
    image = ProcessImage()
    for v in CanopenMaster.declare_variables("drives", settings):
        image.add(v)
    return CanopenMaster("drives", settings, image, lambda f: None)


def test_open_errors_name_what_is_wrong(tmp_path: object) -> None:
    settings = settings_for(unique_channel(), 1, drive_extra={"tpdo": [0x6041, 0x606C]})
    m = _master(settings)
    with pytest.raises(DriverError, match=r"node 1: a CiA 402 drive's TPDOs must map 0x6064sub0"):
        m.open()
    m.close()
    settings = settings_for(unique_channel(), 1, drive_extra={"eds": "/nonexistent.eds"})
    # The settings are checked by the loader's rules when the driver is made, a missing
    # file included (as `plc validate` reports it, without the file position).
    with pytest.raises(ConfigError, match=r"drives\.winch1\.eds: expected an existing file, "
                                          r"found '/nonexistent\.eds'"):
        _master(settings)
    settings = settings_for(unique_channel(), 1, interface="no_such_interface")
    m = _master(settings)
    with pytest.raises(DriverError, match="cannot open CAN interface 'no_such_interface'"):
        m.open()
    m.close()


def test_missing_drive_fails_boot_within_timeout() -> None:
    settings = settings_for(unique_channel(), 1, boot_timeout_ms=50)
    m = _master(settings)
    with pytest.raises(DriverError, match=r"no boot-up within 50 ms from winch1 \(node 1\)"):
        m.open()
    m.close()
    m.close()  # idempotent
