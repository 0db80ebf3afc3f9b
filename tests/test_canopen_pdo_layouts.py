"""Every PDO entry type at the wire level: little-endian, two's complement for signed
integers, IEEE 754 for REAL32/REAL64 (CiA 301), through the master's PdoLayout that the
simulator uses too."""

from __future__ import annotations

import pytest
from canopen.objectdictionary import datatypes

from runtime.drivers.canopen.pdo_mapping import PdoDirection, PdoEntry, PdoLayout


@pytest.mark.parametrize(("data_type", "bits", "value", "wire"), [
    (datatypes.INTEGER8, 8, -2, "fe"),
    (datatypes.UNSIGNED8, 8, 0xA5, "a5"),
    (datatypes.INTEGER16, 16, -300, "d4 fe"),
    (datatypes.UNSIGNED16, 16, 0xBEEF, "ef be"),
    (datatypes.INTEGER32, 32, -70000, "90 ee fe ff"),
    (datatypes.UNSIGNED32, 32, 0x12345678, "78 56 34 12"),
    (datatypes.INTEGER64, 64, -2, "fe ff ff ff ff ff ff ff"),
    (datatypes.UNSIGNED64, 64, 1 << 63, "00 00 00 00 00 00 00 80"),
    (datatypes.REAL32, 32, -2.5, "00 00 20 c0"),
    (datatypes.REAL64, 64, 0.1, "9a 99 99 99 99 99 b9 3f"),
])
def test_each_entry_type_on_the_wire(data_type: int, bits: int, value: float,
                                     wire: str) -> None:
    signed = data_type in datatypes.SIGNED_TYPES
    layout = PdoLayout(PdoDirection.RPDO, 1, 0x201,
                       (PdoEntry(0x2000, 1, bits, signed, "x", data_type),))
    assert layout.pack([value]) == bytes.fromhex(wire)
    assert layout.unpack(bytes.fromhex(wire)) == [value]


def test_mixed_layout_in_frame_order() -> None:
    layout = PdoLayout(PdoDirection.TPDO, 2, 0x283, (
        PdoEntry(0x6041, 0, 16, False, "sw", datatypes.UNSIGNED16),
        PdoEntry(0x6061, 0, 8, True, "mode", datatypes.INTEGER8),
        PdoEntry(0x6064, 0, 32, True, "pos", datatypes.INTEGER32),
        PdoEntry(0x6000, 1, 8, False, "di", datatypes.UNSIGNED8)))
    data = layout.pack([0x0637, 8, -1, 0x81])
    assert data == bytes.fromhex("37 06 08 ff ff ff ff 81") and layout.size_bytes == 8
    assert layout.unpack(data) == [0x0637, 8, -1, 0x81]
    with pytest.raises(ValueError, match="expected 8 data bytes, found 7"):
        layout.unpack(data[:7])
