"""IEC 61131-3 elementary data types and their numpy representation."""

from __future__ import annotations

from enum import Enum

import numpy as np

from runtime.errors import OutOfRangeError


class IecType(Enum):
    """Elementary IEC 61131-3 types supported in the process image.

    ``TIME`` is stored as an LREAL number of seconds, which keeps timers exact on the
    virtual clock and readable in traces.
    """

    BOOL = "BOOL"
    SINT = "SINT"
    INT = "INT"
    DINT = "DINT"
    LINT = "LINT"
    USINT = "USINT"
    UINT = "UINT"
    UDINT = "UDINT"
    ULINT = "ULINT"
    BYTE = "BYTE"
    WORD = "WORD"
    DWORD = "DWORD"
    REAL = "REAL"
    LREAL = "LREAL"
    TIME = "TIME"
    STRING = "STRING"

    @property
    def dtype(self) -> np.dtype[np.generic]:
        """Numpy dtype that stores one element."""
        return np.dtype(_DTYPES[self])

    @property
    def size_bits(self) -> int:
        """Width in bits as used by IEC addresses (BOOL is one bit)."""
        return 1 if self is IecType.BOOL else self.dtype.itemsize * 8

    @property
    def is_integer(self) -> bool:
        """True for the signed and unsigned integer and bit-string types."""
        return self not in (
            IecType.BOOL, IecType.REAL, IecType.LREAL, IecType.TIME, IecType.STRING
        )

    @property
    def is_real(self) -> bool:
        """True for REAL, LREAL and TIME (stored as seconds)."""
        return self in (IecType.REAL, IecType.LREAL, IecType.TIME)

    def limits(self) -> tuple[float, float]:
        """Smallest and largest representable value."""
        if self is IecType.BOOL:
            return (0.0, 1.0)
        if self is IecType.STRING:
            return (float("-inf"), float("inf"))
        if self.is_integer:
            info = np.iinfo(self.dtype)  # type: ignore[type-var]
            return (float(info.min), float(info.max))
        finfo = np.finfo(self.dtype)  # type: ignore[type-var]
        return (float(finfo.min), float(finfo.max))

    def coerce(self, value: object) -> bool | int | float | str:
        """Convert a Python scalar to this type, raising ``ValueError`` when it does not fit.

        Parameters
        ----------
        value
            A bool, int or float (strings are not accepted: the YAML loader converts).
        """
        if isinstance(value, np.generic):
            value = value.item()
        if self is IecType.STRING:
            if not isinstance(value, str):
                raise ValueError(f"expected a STRING, found {value!r}")
            return value
        if self is IecType.BOOL:
            if isinstance(value, bool):
                return value
            if isinstance(value, int) and value in (0, 1):
                return bool(value)
            raise ValueError(f"expected a BOOL, found {value!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"expected a number for {self.value}, found {value!r}")
        lo, hi = self.limits()
        if self.is_integer:
            if isinstance(value, float):
                if not value.is_integer():
                    raise ValueError(f"expected an integer for {self.value}, found {value!r}")
                value = int(value)
            if not lo <= value <= hi:
                raise OutOfRangeError(
                    f"{value} is outside the {self.value} range [{int(lo)}, {int(hi)}]"
                )
            return int(value)
        try:
            fvalue = float(value)
        except OverflowError:
            raise ValueError(f"{str(value)[:20]}... is outside the {self.value} range") from None
        if np.isfinite(fvalue) and not lo <= fvalue <= hi:
            raise OutOfRangeError(f"{value} is outside the {self.value} range")
        return fvalue


_DTYPES: dict[IecType, str] = {
    IecType.BOOL: "bool",
    IecType.SINT: "int8",
    IecType.INT: "int16",
    IecType.DINT: "int32",
    IecType.LINT: "int64",
    IecType.USINT: "uint8",
    IecType.UINT: "uint16",
    IecType.UDINT: "uint32",
    IecType.ULINT: "uint64",
    IecType.BYTE: "uint8",
    IecType.WORD: "uint16",
    IecType.DWORD: "uint32",
    IecType.REAL: "float32",
    IecType.LREAL: "float64",
    IecType.TIME: "float64",
    IecType.STRING: "object",
}


def parse_type(text: str) -> tuple[IecType, tuple[int, ...]]:
    """Parse ``"LREAL"`` or ``"ARRAY[0..24] OF LREAL"`` or ``"LREAL[25]"``.

    Returns
    -------
    (IecType, shape)
        ``shape`` is ``()`` for a scalar and ``(n,)`` for a one-dimensional array.

    Raises
    ------
    ValueError
        When the text names no known type or a bad array bound.
    """
    t = text.strip().upper()
    shape: tuple[int, ...] = ()
    if t.startswith("ARRAY"):
        head, sep, elem = t.partition(" OF ")
        if not sep or "[" not in head or "]" not in head:
            raise ValueError(f"expected 'ARRAY[lo..hi] OF TYPE', found {text!r}")
        bounds = head[head.index("[") + 1 : head.index("]")]
        lo_s, dots, hi_s = bounds.partition("..")
        try:
            lo, hi = int(lo_s), int(hi_s)
        except ValueError:
            raise ValueError(f"expected integer array bounds, found {bounds!r}") from None
        if not dots or hi < lo:
            raise ValueError(f"expected array bounds 'lo..hi' with hi >= lo, found {bounds!r}")
        shape = (hi - lo + 1,)
        t = elem.strip()
    elif t.endswith("]") and "[" in t:
        base, _, n_s = t[:-1].partition("[")
        try:
            n = int(n_s)
        except ValueError:
            raise ValueError(f"expected 'TYPE[n]', found {text!r}") from None
        if n < 1:
            raise ValueError(f"array length must be >= 1, found {n}")
        shape = (n,)
        t = base.strip()
    try:
        return IecType(t), shape
    except ValueError:
        names = ", ".join(m.value for m in IecType)
        raise ValueError(f"expected one of {names}, found {text!r}") from None
