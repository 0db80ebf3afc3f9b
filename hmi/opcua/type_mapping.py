"""IEC 61131-3 types, qualities and units as OPC UA built-in types, status codes and EUs."""

from __future__ import annotations

from typing import Any

from asyncua import ua

IEC_TO_VARIANT: dict[str, ua.VariantType] = {
    "BOOL": ua.VariantType.Boolean,
    "SINT": ua.VariantType.SByte,
    "INT": ua.VariantType.Int16,
    "DINT": ua.VariantType.Int32,
    "LINT": ua.VariantType.Int64,
    "USINT": ua.VariantType.Byte,
    "UINT": ua.VariantType.UInt16,
    "UDINT": ua.VariantType.UInt32,
    "ULINT": ua.VariantType.UInt64,
    "BYTE": ua.VariantType.Byte,
    "WORD": ua.VariantType.UInt16,
    "DWORD": ua.VariantType.UInt32,
    "REAL": ua.VariantType.Float,
    "LREAL": ua.VariantType.Double,
    # TIME is kept in seconds by the runtime; Double seconds keeps it exact and plain.
    "TIME": ua.VariantType.Double,
    "STRING": ua.VariantType.String,
}
"""UA built-in type of each IEC elementary type."""

_FLOATS = (ua.VariantType.Float, ua.VariantType.Double)

QUALITY_TO_STATUS: tuple[ua.StatusCode, ...] = (
    ua.StatusCode(ua.StatusCodes.Good),
    ua.StatusCode(ua.StatusCodes.Uncertain),
    ua.StatusCode(ua.StatusCodes.Bad),
)
"""UA status of the process image's qualities GOOD (0), STALE (1), BAD (2)."""

# UNECE Recommendation 20 common codes of the units the projects use; a unit not listed
# is still shown by name, with UnitId -1 ("no code").
_UNECE_CODES: dict[str, str] = {
    "mm": "MMT", "m": "MTR", "s": "SEC", "ms": "C26", "Hz": "HTZ", "T": "D33", "A": "AMP",
    "V": "VLT", "N": "NEW", "W": "WTT", "rad": "C81", "deg": "DD", "%": "P1", "degC": "CEL",
}
UNECE_NAMESPACE = "http://www.opcfoundation.org/UA/units/un/cefact"


def variant_type(iec_type: str) -> ua.VariantType:
    """The UA built-in type of an IEC type name.

    Raises
    ------
    ValueError
        Not an IEC elementary type the runtime supports.
    """
    try:
        return IEC_TO_VARIANT[iec_type]
    except KeyError:
        raise ValueError(f"no OPC UA type for IEC type {iec_type!r}") from None


def to_variant(value: Any, vtype: ua.VariantType, is_array: bool) -> ua.Variant:
    """A snapshot value (scalar, or list for arrays) as a Variant of ``vtype``."""
    if is_array:
        items = [_scalar(v, vtype) for v in value]
        return ua.Variant(items, vtype, Dimensions=[len(items)])
    return ua.Variant(_scalar(value, vtype), vtype)


def _scalar(value: Any, vtype: ua.VariantType) -> Any:
    if hasattr(value, "item"):  # a numpy scalar from a driver's latch
        value = value.item()
    if vtype in _FLOATS:
        return float(value)
    if vtype is ua.VariantType.Boolean:
        return bool(value)
    if vtype is ua.VariantType.String:
        return str(value)
    return int(value)


def from_variant(variant: ua.Variant, vtype: ua.VariantType, is_array: bool) -> Any:
    """A value written by a client, for ``PlcView.write_variable``.

    Raises
    ------
    TypeError
        The Variant's type or rank is not the node's (BadTypeMismatch).
    """
    if variant.VariantType is not vtype:
        raise TypeError(f"expected {vtype.name}, found {variant.VariantType.name}")
    value = variant.Value
    if is_array != isinstance(value, list):
        raise TypeError("expected an array" if is_array else "expected a scalar")
    return value


def engineering_units(unit: str) -> ua.EUInformation:
    """The EUInformation of a unit name (``"mm"``, ``"mT"``, ...)."""
    code = _UNECE_CODES.get(unit)
    unit_id = -1
    if code is not None:
        unit_id = 0
        for ch in code:  # OPC UA Part 8: the code's characters packed big-endian in an Int32
            unit_id = (unit_id << 8) | ord(ch)
    return ua.EUInformation(NamespaceUri=UNECE_NAMESPACE, UnitId=unit_id,
                            DisplayName=ua.LocalizedText(unit), Description=ua.LocalizedText(unit))
