"""Python code that converts a value of one ST type to another (implicit on assignment,
explicit in ``X_TO_Y``)."""

from __future__ import annotations

from io_config.structured_text.int_ranges import Range, register_range, type_range, within
from io_config.structured_text.types import Elementary, EnumType, StType


def wrap_code(code: str, t: Elementary) -> str:
    """``code`` wrapped to the width of integer type ``t`` (inline: no call cost).

    The whole text is parenthesised: it is an operand of whatever encloses it, and
    ``a * ((x + K) & M) - K`` would subtract ``K`` after the product.
    """
    if t.name == "ANY_INT":
        return code
    mask = (1 << t.bits) - 1
    if t.signed:
        half = 1 << (t.bits - 1)
        return f"(((({code}) + {half}) & {mask}) - {half})"
    return f"(({code}) & {mask})"


def wrap_register_code(code: str, t: Elementary) -> str:
    """``code`` wrapped to the 64-bit register of an intermediate of static type ``t``."""
    lo, hi = register_range(t)
    if lo == 0:
        return f"(({code}) & {hi})"
    return f"(((({code}) + {-lo}) & {hi - lo}) + {lo})"


def narrow_code(code: str, src: Elementary, dst: Elementary, rng: Range | None) -> str:
    """``code``, an integer of static type ``src`` whose values lie in ``rng``, narrowed
    to ``dst``: wrapped only when a value can be outside ``dst``."""
    if dst.name == "ANY_INT":
        return code
    if within(rng or type_range(src), type_range(dst)):
        return code
    return wrap_code(code, dst)


def same_family(a: StType, b: StType) -> bool:
    """Types whose values can be assigned one to the other with an implicit conversion."""
    if isinstance(a, EnumType) and isinstance(b, EnumType):
        return a is b
    if isinstance(a, EnumType) or isinstance(b, EnumType):
        other = b if isinstance(a, EnumType) else a
        return isinstance(other, Elementary) and other.is_int
    if isinstance(a, Elementary) and isinstance(b, Elementary):
        if a.is_numeric and b.is_numeric:
            return True
        # STRING, WSTRING, CHAR and WCHAR convert only explicitly (see characters.py).
        return (a.is_bool and b.is_bool) or (a.is_time and b.is_time) or (
            (a.is_string or a.is_char) and a.name == b.name)
    return a is b or a == b


def convert_code(code: str, src: StType, dst: StType, const: object = None,
                 rng: Range | None = None) -> str:
    """``code`` (of type ``src``) as a value of type ``dst``; the types must be of one
    family (:func:`same_family`). ``rng`` holds every value of an integer ``code``
    (default: the range of ``src``); integers are narrowed to ``dst`` here, the only
    place besides explicit conversions where a 64-bit intermediate is cut."""
    if isinstance(dst, EnumType) and isinstance(src, Elementary):
        dst = dst.base  # an integer stored in an enumeration: narrowed to its base type
    if isinstance(dst, EnumType) or isinstance(src, EnumType):
        return code
    if not (isinstance(src, Elementary) and isinstance(dst, Elementary)):
        return code
    if dst.is_int:
        if src.is_real:
            return f"_rt_real_to_int({code}, {dst.bits}, {dst.signed})"
        if src.is_int:
            if const is not None and isinstance(const, int):
                from function_blocks.st_runtime.integers import wrap
                return repr(wrap(const, dst.bits, dst.signed)) if dst.name != "ANY_INT" \
                    else repr(const)
            return narrow_code(code, src, dst, rng)
        return code
    if dst.name == "REAL":
        if src.name == "REAL":
            return code
        from function_blocks.st_runtime.conversions import f32, int_to_f32
        if isinstance(const, int) and not isinstance(const, bool):
            return repr(int_to_f32(const))
        if const is not None and isinstance(const, float):
            return repr(f32(const))
        if src.is_int:
            lo, hi = rng or type_range(src)
            if max(-lo, hi) <= 1 << 24:
                return f"float({code})"  # exact in a float32
            if max(-lo, hi) <= 1 << 53:
                return f"_rt_f32({code})"  # exact in a double: rounded once
            return f"_rt_int_to_f32({code})"
        return f"_rt_f32({code})"
    if dst.name in ("LREAL", "ANY_REAL"):
        if src.is_int:
            if const is not None:
                return repr(float(const))  # type: ignore[arg-type]
            return f"float({code})"
        return code
    if dst.is_string and dst.length and src.is_string and (
            src.length == 0 or src.length > dst.length):
        if isinstance(const, str):
            return repr(const[: dst.length])
        return f"({code})[:{dst.length}]"
    return code
