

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
    """Little-endian, two's complement for signed, IEEE 754 for REAL (CiA 301 7.1)."""
    signed = data_type in datatypes.SIGNED_TYPES
    layout = PdoLayout(PdoDirection.RPDO, 1, 0x201,
                       (PdoEntry(0x2000, 1, bits, signed, "x", data_type),))
    assert layout.pack([value]) == h(wire)
    assert layout.unpack(h(wire)) == [value]
