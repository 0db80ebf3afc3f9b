"""IEC type conversions (``*_TO_*``), REAL (float32) rounding and TIME values.

TIME is held as float seconds, as in the process image (:class:`runtime.iec_types.IecType`):
``TIME_TO_DINT`` gives milliseconds, ``DINT_TO_TIME`` takes them.
"""

from __future__ import annotations

import datetime
import math
import struct

from function_blocks.st_runtime.integers import wrap

_F32 = struct.Struct("<f")


def f32(value: float) -> float:
    """``value`` rounded to the nearest IEEE float32 (REAL), as a Python float.

    One rounding of an exact double result of +, -, *, / or SQRT of two float32
    operands gives the float32 result (53 >= 2 * 24 + 2), so rounding each REAL
    operation reproduces single-precision arithmetic.
    """
    try:
        return float(_F32.unpack(_F32.pack(value))[0])
    except OverflowError:
        return math.copysign(math.inf, value)


def int_to_f32(value: int) -> float:
    """The float32 nearest to an integer (ties to even), rounded once.

    ``f32(float(value))`` rounds twice for ``|value| > 2**53``: to a double, then to a
    float32. Here the value is cut to 30 significant bits with a sticky bit for what
    was cut; that is exact in a double and rounds to the same float32 as the integer.
    """
    a = abs(value)
    if a <= 1 << 53:
        return f32(float(value))
    shift = a.bit_length() - 30
    m = a >> shift
    if a & ((1 << shift) - 1):
        m |= 1
    return f32(math.copysign(math.ldexp(float(m), shift), value))


def round_half_away(value: float) -> int:
    """Nearest integer, halves away from zero (REAL_TO_INT as CODESYS and TwinCAT do).

    Exact: ``floor(x + 0.5)`` would round 0.49999999999999994 up and 2**52 + 1 to
    2**52 + 2 (the sum is rounded to a double first); ``x - floor(x)`` is exact.
    """
    if not math.isfinite(value):
        return 0
    a = abs(value)
    whole = math.floor(a)
    if a - whole >= 0.5:
        whole += 1
    return whole if value >= 0 else -whole


def real_to_int(value: float, bits: int, signed: bool) -> int:
    """A REAL/LREAL rounded to the nearest integer and wrapped at the target width."""
    return wrap(round_half_away(value), bits, signed)


def trunc_to_int(value: float, bits: int, signed: bool) -> int:
    """``TRUNC``: toward zero, wrapped at the target width (0 for NaN and infinities)."""
    if not math.isfinite(value):
        return 0
    return wrap(int(value), bits, signed)


def time_to_ms(seconds: float) -> int:
    """A TIME (s) as integer milliseconds, the IEC integer view of TIME."""
    return round_half_away(seconds * 1000.0)


#: TIME values are whole nanoseconds (held as float seconds, as in the process image).
NS_PER_S = 1_000_000_000


def time_grid(seconds: float) -> float:
    """``seconds`` on the nanosecond grid of TIME: the result of every TIME operation,
    so that sums and multiples of literals compare equal as they do on a PLC."""
    return round(seconds * NS_PER_S) / NS_PER_S


def time_to_ns(seconds: float) -> int:
    """An LTIME (s) as integer nanoseconds, the IEC integer view of LTIME."""
    return round(seconds * NS_PER_S)


def ns_to_time(ns: float) -> float:
    """Nanoseconds to an LTIME (s), on its grid."""
    return round(ns) / NS_PER_S


def dt_to_date(seconds: int) -> int:
    """``DT_TO_DATE``: the midnight of the day (DATE and DT count seconds since 1970)."""
    return seconds - seconds % 86_400


def dt_to_tod(seconds: int) -> int:
    """``DT_TO_TOD``: the time of day, in ms since midnight (TOD's count)."""
    return seconds % 86_400 * 1000


def time_ratio(a: float, b: float) -> int:
    """``TIME / TIME``: the quotient of the two nanosecond counts, toward zero.

    Raises
    ------
    ZeroDivisionError
        When ``b`` is zero.
    """
    from function_blocks.st_runtime.integers import idiv
    return idiv(round(a * NS_PER_S), round(b * NS_PER_S))


def ms_to_time(ms: float) -> float:
    """Milliseconds to a TIME (s), on its grid."""
    return time_grid(float(ms) / 1000.0)


def time_to_string(seconds: float) -> str:
    """``T#1s500ms`` form of a TIME, down to the millisecond."""
    return _duration_text("T#", time_to_ms(seconds), 1)


def ltime_to_string(seconds: float) -> str:
    """``LTIME#1s500ms20us3ns`` form of an LTIME, down to the nanosecond."""
    return _duration_text("LTIME#", time_to_ns(seconds), 1_000_000)


def _duration_text(prefix: str, count: int, per_ms: int) -> str:
    """``count`` units of ``1 / per_ms`` ms as d h m s ms (us ns) parts, the zero ones
    left out (0 is ``0ms``)."""
    sign = "-" if count < 0 else ""
    count = abs(count)
    units = [("d", 86_400_000), ("h", 3_600_000), ("m", 60_000), ("s", 1000), ("ms", 1)]
    sizes = [(u, size * per_ms) for u, size in units]
    if per_ms == 1_000_000:
        sizes += [("us", 1000), ("ns", 1)]
    parts = []
    for unit, size in sizes:
        if count >= size:
            parts.append(f"{count // size}{unit}")
            count %= size
    return f"{prefix}{sign}{''.join(parts) or '0ms'}"


def date_to_string(seconds: int) -> str:
    """``D#1996-05-06``: a DATE (seconds since 1970, at midnight)."""
    return "D#" + _utc(seconds).strftime("%Y-%m-%d")


def dt_to_string(seconds: int) -> str:
    """``DT#1996-05-06-15:36:30``: a DT (seconds since 1970)."""
    return "DT#" + _utc(seconds).strftime("%Y-%m-%d-%H:%M:%S")


def tod_to_string(ms: int) -> str:
    """``TOD#15:36:30.123``: a TOD (ms since midnight); no fraction on a whole second."""
    s, frac = divmod(int(ms) % 86_400_000, 1000)
    text = f"TOD#{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}"
    return text + (f".{frac:03d}" if frac else "")


def _utc(seconds: int) -> datetime.datetime:
    return datetime.datetime(1970, 1, 1) + datetime.timedelta(seconds=int(seconds))


def real_to_string(value: float) -> str:
    """An LREAL as the shortest text that reads back as the same number, with its
    decimal point (``1.5``, ``-23.0``, ``1E+20``), as TwinCAT's LREAL_TO_STRING."""
    return repr(float(value)).upper()


def single_to_string(value: float) -> str:
    """A REAL as the shortest text that reads back as the same float32 (``1234.4``, not
    the double ``1234.4000244140625``), as TwinCAT's REAL_TO_STRING."""
    value = float(value)
    if not math.isfinite(value):
        return repr(value).upper()
    for digits in range(1, 10):
        text = f"{value:.{digits}g}"
        if f32(float(text)) == value:
            break
    return repr(float(text)).upper()


def bool_to_string(value: bool) -> str:
    """``TRUE`` or ``FALSE``."""
    return "TRUE" if value else "FALSE"


def string_to_int(text: str, bits: int, signed: bool) -> int:
    """Leading integer of a STRING (0 when there is none), wrapped."""
    t = text.strip().replace("_", "")
    try:
        if "#" in t:
            base, _, digits = t.partition("#")
            return wrap(int(digits, int(base)), bits, signed)
        return wrap(int(float(t)) if "." in t or "e" in t.lower() else int(t), bits, signed)
    except ValueError:
        return 0


def string_to_real(text: str) -> float:
    """A STRING read as a number (0.0 when it is not one)."""
    try:
        return float(text.strip().replace("_", ""))
    except ValueError:
        return 0.0
