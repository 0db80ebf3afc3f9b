"""IEC 61131-3 types of EDS data types, and whether a chosen IEC type holds an object."""

from __future__ import annotations

from canopen.objectdictionary import datatypes

from runtime.iec_types import IecType

_DEFAULT: dict[int, IecType] = {
    datatypes.BOOLEAN: IecType.BOOL,
    datatypes.INTEGER8: IecType.SINT,
    datatypes.INTEGER16: IecType.INT,
    datatypes.INTEGER24: IecType.DINT,
    datatypes.INTEGER32: IecType.DINT,
    datatypes.INTEGER40: IecType.LINT,
    datatypes.INTEGER48: IecType.LINT,
    datatypes.INTEGER56: IecType.LINT,
    datatypes.INTEGER64: IecType.LINT,
    datatypes.UNSIGNED8: IecType.USINT,
    datatypes.UNSIGNED16: IecType.UINT,
    datatypes.UNSIGNED24: IecType.UDINT,
    datatypes.UNSIGNED32: IecType.UDINT,
    datatypes.UNSIGNED40: IecType.ULINT,
    datatypes.UNSIGNED48: IecType.ULINT,
    datatypes.UNSIGNED56: IecType.ULINT,
    datatypes.UNSIGNED64: IecType.ULINT,
    datatypes.REAL32: IecType.REAL,
    datatypes.REAL64: IecType.LREAL,
}


def iec_type_of(data_type: int) -> IecType | None:
    """The IEC type that holds every value of an EDS data type, None when there is none."""
    return _DEFAULT.get(data_type)


def _range(data_type: int, size_bits: int) -> tuple[float, float]:
    if data_type in datatypes.SIGNED_TYPES:
        return (-(2.0 ** (size_bits - 1)), 2.0 ** (size_bits - 1) - 1)
    return (0.0, 2.0 ** size_bits - 1)


def type_fits(iec_type: IecType, data_type: int, size_bits: int) -> str | None:
    """Why ``iec_type`` cannot hold every value of the EDS type, None when it can.

    Integer objects fit integer types (or LREAL up to 53 bits, REAL up to 24) whose
    range contains the object's; REAL32 fits REAL and LREAL, REAL64 only LREAL.
    """
    if data_type in datatypes.FLOAT_TYPES:
        if iec_type is IecType.LREAL or (iec_type is IecType.REAL
                                         and data_type == datatypes.REAL32):
            return None
        return "a floating-point object needs REAL or LREAL"
    if data_type == datatypes.BOOLEAN:
        return None if iec_type is IecType.BOOL else "a BOOLEAN object needs BOOL"
    if data_type not in datatypes.INTEGER_TYPES:
        return "the object is not a number"
    if iec_type.is_real:
        mantissa = 53 if iec_type is not IecType.REAL else 24
        return None if size_bits <= mantissa else (
            f"{iec_type.value} holds integers exactly only up to {mantissa} bits")
    if not iec_type.is_integer:
        return f"an integer object needs an integer type, not {iec_type.value}"
    lo, hi = _range(data_type, size_bits)
    tlo, thi = iec_type.limits()
    if lo < tlo or hi > thi:
        return (f"{iec_type.value} ({tlo:.0f}..{thi:.0f}) cannot hold "
                f"{lo:.0f}..{hi:.0f}")
    return None
