"""Register codec: each data type and byte/word order against hand-computed registers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.drivers.modbus.data_type import ByteOrder, ModbusDataType, WordOrder
from runtime.drivers.modbus.register_codec import decode_registers, encode_values
from runtime.drivers.modbus.register_map import AnalogInputMap

B, L = ByteOrder.BIG, ByteOrder.LITTLE
WB, WL = WordOrder.BIG, WordOrder.LITTLE

# (type, value, byte order, word order, registers as a device of that layout holds them)
CASES = [
    (ModbusDataType.INT16, -2, B, WB, [0xFFFE]),
    (ModbusDataType.INT16, 0x1234, L, WB, [0x3412]),
    (ModbusDataType.INT16, -32768, B, WB, [0x8000]),
    (ModbusDataType.UINT16, 0xBEEF, B, WB, [0xBEEF]),
    (ModbusDataType.UINT16, 0xBEEF, L, WL, [0xEFBE]),
    (ModbusDataType.INT32, 0x12345678, B, WB, [0x1234, 0x5678]),
    (ModbusDataType.INT32, 0x12345678, B, WL, [0x5678, 0x1234]),
    (ModbusDataType.INT32, 0x12345678, L, WB, [0x3412, 0x7856]),
    (ModbusDataType.INT32, 0x12345678, L, WL, [0x7856, 0x3412]),
    (ModbusDataType.INT32, -1, B, WL, [0xFFFF, 0xFFFF]),
    (ModbusDataType.INT32, -65536, B, WB, [0xFFFF, 0x0000]),
    (ModbusDataType.INT32, -65536, B, WL, [0x0000, 0xFFFF]),
    (ModbusDataType.UINT32, 0xDEADBEEF, B, WB, [0xDEAD, 0xBEEF]),
    (ModbusDataType.UINT32, 0xDEADBEEF, L, WL, [0xEFBE, 0xADDE]),
    (ModbusDataType.FLOAT32, 1.0, B, WB, [0x3F80, 0x0000]),
    (ModbusDataType.FLOAT32, 1.0, B, WL, [0x0000, 0x3F80]),
    (ModbusDataType.FLOAT32, -2.5, B, WB, [0xC020, 0x0000]),
    (ModbusDataType.FLOAT32, -2.5, L, WB, [0x20C0, 0x0000]),
    (ModbusDataType.FLOAT64, 1.0, B, WB, [0x3FF0, 0, 0, 0]),
    (ModbusDataType.FLOAT64, 1.0, B, WL, [0, 0, 0, 0x3FF0]),
    (ModbusDataType.FLOAT64, 1.0, L, WB, [0xF03F, 0, 0, 0]),
    (ModbusDataType.FLOAT64, -0.1, B, WB, [0xBFB9, 0x9999, 0x9999, 0x999A]),
    (ModbusDataType.FLOAT64, -0.1, L, WL, [0x9A99, 0x9999, 0x9999, 0xB9BF]),
]


@pytest.mark.parametrize(("dtype", "value", "bo", "wo", "regs"), CASES)
def test_decode_matches_hand_computed_registers(dtype, value, bo, wo, regs) -> None:
    out = decode_registers(np.array(regs * 3, dtype=np.uint16), dtype, bo, wo)
    assert out.shape == (3,)
    np.testing.assert_array_equal(out, [value] * 3)


@pytest.mark.parametrize(("dtype", "value", "bo", "wo", "regs"), CASES)
def test_encode_gives_hand_computed_registers(dtype, value, bo, wo, regs) -> None:
    out = encode_values(np.array([value, value]), dtype, bo, wo)
    assert out.dtype == np.uint16
    assert out.tolist() == regs * 2


def test_decode_rejects_partial_value() -> None:
    with pytest.raises(ValueError, match="multiple of 2 registers"):
        decode_registers(np.zeros(3, dtype=np.uint16), ModbusDataType.INT32)


def test_encode_rejects_out_of_range() -> None:
    with pytest.raises(ValueError, match=r"\[-32768, 32767\]"):
        encode_values([40000], ModbusDataType.INT16)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(-(2**31), 2**31 - 1), min_size=1, max_size=30),
    st.sampled_from(list(ByteOrder)),
    st.sampled_from(list(WordOrder)),
)
def test_int32_round_trip(values: list[int], bo: ByteOrder, wo: WordOrder) -> None:
    regs = encode_values(np.array(values), ModbusDataType.INT32, bo, wo)
    np.testing.assert_array_equal(decode_registers(regs, ModbusDataType.INT32, bo, wo), values)


def test_map_scaling_per_channel_and_common() -> None:
    common = AnalogInputMap(channels=3, scale=np.array(0.5), offset=np.array(1.0))
    out = np.zeros(3)
    common.scale_into(np.array([0, 2, -4]), out)
    np.testing.assert_allclose(out, [1.0, 2.0, -1.0])
    per = AnalogInputMap(channels=3, scale=np.array([1.0, 2.0, 3.0]))
    per.scale_into(np.array([1, 1, 1]), out)
    np.testing.assert_allclose(out, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"expected one number or 3 numbers, found shape \(2,\)"):
        AnalogInputMap(channels=3, scale=np.array([1.0, 2.0]))


def test_map_splits_long_blocks_on_value_boundaries() -> None:
    m = AnalogInputMap(channels=100, start_address=10, data_type=ModbusDataType.FLOAT64)
    spans = m.read_spans()
    assert spans == [(10, 124), (134, 124), (258, 124), (382, 28)]
    assert sum(c for _, c in spans) == 400
