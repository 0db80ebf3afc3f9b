"""Conversion between 16-bit register blocks and numeric values, vectorized.

A block of ``n`` values of a type that takes ``w`` registers each is decoded in one
numpy step: reshape to ``(n, w)``, undo the device's byte and word order to get the
big-endian layout, and reinterpret the bytes. Encoding is the exact inverse.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from runtime.drivers.modbus.data_type import ByteOrder, ModbusDataType, WordOrder


def decode_registers(
    registers: Sequence[int] | np.ndarray,
    data_type: ModbusDataType,
    byte_order: ByteOrder = ByteOrder.BIG,
    word_order: WordOrder = WordOrder.BIG,
) -> np.ndarray:
    """Decode a register block into values.

    Parameters
    ----------
    registers
        Register values as received, each 0..65535, shape ``(n * w,)`` with
        ``w = data_type.registers``.
    data_type, byte_order, word_order
        Layout of each value in the device.

    Returns
    -------
    np.ndarray
        Shape ``(n,)``; int64 for the integer types, float64 for the float types.

    Raises
    ------
    ValueError
        When the block length is not a multiple of ``w``.
    """
    words = np.asarray(registers, dtype=np.uint16)
    w = data_type.registers
    if words.ndim != 1 or words.size % w:
        raise ValueError(
            f"expected a flat block of a multiple of {w} registers for {data_type.value}, "
            f"found shape {words.shape}"
        )
    grid = words.reshape(-1, w)
    if byte_order is ByteOrder.LITTLE:
        grid = grid.byteswap()
    if word_order is WordOrder.LITTLE and w > 1:
        grid = grid[:, ::-1]
    raw = np.ascontiguousarray(grid, dtype=">u2").view(data_type.big_endian_dtype).reshape(-1)
    out_dtype = np.float64 if data_type.is_float else np.int64
    return raw.astype(out_dtype)


def encode_values(
    values: Sequence[float] | np.ndarray,
    data_type: ModbusDataType,
    byte_order: ByteOrder = ByteOrder.BIG,
    word_order: WordOrder = WordOrder.BIG,
) -> np.ndarray:
    """Encode values into the registers a device of this layout would hold.

    Parameters
    ----------
    values
        Shape ``(n,)``; integers are range-checked for the integer types, floats are
        rounded to the nearest integer for them.
    data_type, byte_order, word_order
        Layout of each value in the device.

    Returns
    -------
    np.ndarray
        uint16 registers, shape ``(n * data_type.registers,)``.

    Raises
    ------
    ValueError
        When a value does not fit the integer type.
    """
    arr = np.atleast_1d(np.asarray(values))
    be = data_type.big_endian_dtype
    if not data_type.is_float:
        rounded = np.rint(arr.astype(np.float64)) if arr.dtype.kind == "f" else arr
        lo, hi = data_type.integer_range
        if rounded.size and (rounded.min() < lo or rounded.max() > hi):
            raise ValueError(
                f"expected values in [{lo}, {hi}] for {data_type.value}, "
                f"found [{rounded.min()}, {rounded.max()}]"
            )
        typed = rounded.astype(be)
    else:
        typed = arr.astype(be)
    w = data_type.registers
    grid = typed.reshape(-1).view(">u2").reshape(-1, w)
    if word_order is WordOrder.LITTLE and w > 1:
        grid = grid[:, ::-1]
    native = grid.astype(np.uint16)
    if byte_order is ByteOrder.LITTLE:
        native = native.byteswap()
    return native.reshape(-1)
