"""Pointers and references of ST code, with a memory model that cannot corrupt the
interpreter.

A pointer is a :class:`Pointer`, a typed-free handle: the *root* it was taken from (a
container and a key, an aggregate object, or a :class:`Cell` of a Python local) plus a
byte offset into the root's byte image. ``POINTER TO T`` gives the handle its type only
where it is dereferenced: ``p^`` reads ``SIZEOF(T)`` bytes at the offset. When the root
holds a ``T`` at exactly that offset the value is read and written directly; otherwise
the bytes are taken from the root's byte image (elementary fields packed little-endian,
as TwinCAT lays them out on x64) and a write is unpacked back into the fields it
touches. Every dereference is checked against the root's extent: a null pointer or an
offset outside the root raises :class:`PointerFault`, which the compiled block turns
into an ``StRuntimeError`` naming the ST line. Nothing else can be reached.

Layouts are hashable specifications built by the compiler
(:mod:`io_config.structured_text.pointer_layout`):

``("B",)`` BOOL, ``("I", size, signed)`` integers and bit strings, ``("F", size)``
REAL/LREAL, ``("T", size)`` TIME (UDINT ms) and LTIME (ULINT ns), ``("C", width)`` CHAR
and WCHAR, ``("S", length, width)`` STRING[n]/WSTRING[n] (n + 1 characters),
``("A", elem, count)`` arrays, ``("R", name, ((attr, field), ...))`` structs (a 4th
element: the largest member alignment of its ``pack_mode``),
``("U", name, size, align)`` a UNION (its object holds the bytes, ``raw``), ``("P",)`` a
pointer, ``("O", name)`` an FB instance (no byte image).
"""

from __future__ import annotations

import struct as _struct
from collections.abc import Callable, Iterator
from functools import cache, partial
from operator import getitem, setitem
from typing import Any

Spec = tuple[Any, ...]

#: Largest alignment of a field (TwinCAT 3 on x64: ``pack_mode`` 8).
MAX_ALIGN = 8


class PointerFault(Exception):
    """A dereference of a null pointer, or outside what the pointer was taken from
    (TwinCAT's page fault, here a block error naming the ST line)."""

    st_kind = "invalid pointer"


# -- layouts ----------------------------------------------------------------------


@cache
def size_of(spec: Spec) -> int:
    """Size in bytes of a value of layout ``spec`` (TwinCAT's ``SIZEOF``)."""
    kind = spec[0]
    if kind == "B":
        return 1
    if kind in ("I", "F", "T"):
        return int(spec[1])
    if kind == "C":
        return int(spec[1])
    if kind == "S":
        return (int(spec[1]) + 1) * int(spec[2])
    if kind == "A":
        return size_of(spec[1]) * int(spec[2])
    if kind == "P":
        return 8
    if kind == "R":
        return _struct_layout(spec)[1]
    if kind == "U":
        return int(spec[2])
    return 0


@cache
def align_of(spec: Spec) -> int:
    """Alignment in bytes: an elementary type's size up to 8, a string's 1 (its
    characters'), an array's its element's, a struct's its largest field's."""
    kind = spec[0]
    if kind == "S":
        return int(spec[2])
    if kind == "A":
        return align_of(spec[1])
    if kind == "R":
        return min(max((align_of(f) for _, f in spec[2]), default=1), _pack(spec))
    if kind == "U":
        return int(spec[3])
    return max(1, min(size_of(spec), MAX_ALIGN))


def _pack(spec: Spec) -> int:
    """The largest member alignment of a struct: its ``pack_mode`` (a 4th element of
    its ``R`` spec), else :data:`MAX_ALIGN`."""
    return int(spec[3]) if len(spec) > 3 else MAX_ALIGN


@cache
def _struct_layout(spec: Spec) -> tuple[tuple[tuple[str, int, Spec], ...], int]:
    """((attr, offset, field spec), ...) and the padded size of a struct."""
    fields = []
    offset = 0
    for attr, fspec in spec[2]:
        a = min(align_of(fspec), _pack(spec))
        offset = (offset + a - 1) // a * a
        fields.append((attr, offset, fspec))
        offset += size_of(fspec)
    a = align_of(spec)
    return tuple(fields), (offset + a - 1) // a * a


def _compatible(have: Spec, want: Spec) -> bool:
    """Whether a ``want`` at the place of a ``have`` is read and written as the value
    itself (a STRING of any length over a STRING: up to the NUL)."""
    if have == want:
        return True
    if have[0] == "O" == want[0]:
        return True  # an instance of a derived block (the compiler checked it)
    return bool(have[0] == "S" == want[0] and have[2] == want[2])


def pack(spec: Spec, value: Any) -> bytes:
    """The byte image of ``value``."""
    kind = spec[0]
    if kind == "B":
        return b"\x01" if value else b"\x00"
    if kind == "I":
        n = int(spec[1])
        v = int(value) & ((1 << (8 * n)) - 1)
        return v.to_bytes(n, "little")
    if kind == "F":
        return _struct.pack("<f" if spec[1] == 4 else "<d", float(value))
    if kind == "T":
        scale = 1000 if spec[1] == 4 else 1_000_000_000
        v = round(float(value) * scale) & ((1 << (8 * int(spec[1]))) - 1)
        return v.to_bytes(int(spec[1]), "little")
    if kind == "C":
        return ord(value[:1] or "\x00").to_bytes(int(spec[1]), "little")
    if kind == "S":
        n, w = int(spec[1]), int(spec[2])
        text = str(value)[:n]
        raw = b"".join(ord(c).to_bytes(w, "little") for c in text)
        return raw + b"\x00" * ((n + 1) * w - len(raw))
    if kind == "A":
        elem = spec[1]
        return b"".join(pack(elem, value[k]) for k in range(int(spec[2])))
    if kind == "R":
        fields, size = _struct_layout(spec)
        out = bytearray(size)
        for attr, off, fspec in fields:
            data = pack(fspec, getattr(value, attr))
            out[off:off + len(data)] = data
        return bytes(out)
    if kind == "U":
        return bytes(value.raw)
    raise PointerFault(f"a {'pointer' if kind == 'P' else spec[1]} has no byte image here")


def unpack(spec: Spec, data: bytes) -> Any:
    """The value whose byte image is ``data`` (elementary layouts)."""
    kind = spec[0]
    if kind == "B":
        return data[0] != 0
    if kind == "I":
        return int.from_bytes(data, "little", signed=bool(spec[2]))
    if kind == "F":
        return _struct.unpack("<f" if spec[1] == 4 else "<d", data)[0]
    if kind == "T":
        scale = 1000 if spec[1] == 4 else 1_000_000_000
        return int.from_bytes(data, "little") / scale
    if kind == "C":
        return chr(int.from_bytes(data, "little"))
    if kind == "S":
        n, w = int(spec[1]), int(spec[2])
        chars = []
        for k in range(0, min(len(data), n * w), w):
            code = int.from_bytes(data[k:k + w], "little")
            if code == 0:
                break
            chars.append(chr(code))
        return "".join(chars)
    raise PointerFault(f"cannot read the bytes as {spec}")


# -- roots ------------------------------------------------------------------------


class Cell:
    """A Python local made addressable: reads and writes go through the generated
    function's closures, so the local stays what the rest of its code uses."""

    __slots__ = ("get", "set")

    def __init__(self, get: Callable[[], Any], set_: Callable[[Any], None]) -> None:
        self.get = get
        self.set = set_


#: Kinds of root: ``holder[key]``, ``getattr(holder, key)``, ``holder`` itself (an
#: array, struct or instance, changed in place), a :class:`Cell`.
ITEM, ATTR, VALUE, CELL = 0, 1, 2, 3


class Pointer:
    """A location: a root (``holder``, ``key``, ``kind``, its layout) and a byte offset.

    Two pointers are equal when they name the same root at the same offset; a pointer
    is never equal to 0 (the null pointer is the integer 0).
    """

    __slots__ = ("holder", "key", "kind", "offset", "spec")

    def __init__(self, holder: Any, key: Any, kind: int, spec: Spec, offset: int = 0) -> None:
        self.holder = holder
        self.key = key
        self.kind = kind
        self.spec = spec
        self.offset = offset

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Pointer) and other.holder is self.holder
                and other.key == self.key and other.offset == self.offset)

    def __hash__(self) -> int:
        return hash((id(self.holder), self.offset))

    def __copy__(self) -> Pointer:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> Pointer:
        return self  # a copy of a pointer names the same place

    def __repr__(self) -> str:
        return f"<pointer +{self.offset} into {self.spec}>"

    def root_get(self) -> Any:
        """The root's value."""
        if self.kind == ITEM:
            return self.holder[self.key]
        if self.kind == ATTR:
            return getattr(self.holder, self.key)
        if self.kind == CELL:
            return self.holder.get()
        return self.holder

    def root_set(self, value: Any) -> None:
        """Store a new value of the root (an elementary root)."""
        if self.kind == ITEM:
            self.holder[self.key] = value
        elif self.kind == ATTR:
            setattr(self.holder, self.key, value)
        elif self.kind == CELL:
            self.holder.set(value)
        else:
            raise PointerFault("cannot replace the object the pointer was taken from")


def _check(p: Any, size: int) -> Pointer:
    if not isinstance(p, Pointer):
        raise PointerFault("dereference of a null pointer (0)")
    extent = size_of(p.spec)
    if p.offset < 0 or p.offset + size > extent:
        raise PointerFault(f"{size} bytes at offset {p.offset} are outside the "
                           f"{extent} bytes the pointer was taken from")
    return p


def _locate(p: Pointer, want: Spec) -> tuple[Callable[[], Any], Callable[[Any], None],
                                              Spec] | None:
    """(get, set, layout there) of the value at ``p`` when it is a ``want`` itself."""
    get: Callable[[], Any] = p.root_get
    put: Callable[[Any], None] = p.root_set
    spec, off = p.spec, p.offset
    while True:
        if off == 0 and _compatible(spec, want):
            return get, put, spec
        kind = spec[0]
        if kind == "A":
            esize = size_of(spec[1])
            k, off = divmod(off, esize) if esize else (0, off)
            if k >= int(spec[2]):
                return None
            lst = get()
            get, put = partial(getitem, lst, k), partial(setitem, lst, k)
            spec = spec[1]
        elif kind == "R":
            obj = get()
            hit = next((f for f in _struct_layout(spec)[0]
                        if f[1] <= off < f[1] + max(size_of(f[2]), 1)), None)
            if hit is None:
                return None  # padding
            attr, foff, fspec = hit
            off -= foff
            get, put = partial(getattr, obj, attr), partial(setattr, obj, attr)
            spec = fspec
        else:
            return None


def _read(spec: Spec, value: Any, off: int, n: int) -> bytes:
    """``n`` bytes at ``off`` of the byte image of ``value`` (only the fields they
    touch are packed)."""
    kind = spec[0]
    if kind == "A":
        esize = size_of(spec[1])
        out = bytearray()
        k = off // esize
        pos = off - k * esize
        while len(out) < n:
            data = _read(spec[1], value[k], pos, min(esize - pos, n - len(out)))
            out += data
            k, pos = k + 1, 0
        return bytes(out)
    if kind == "U":
        return bytes(value.raw[off:off + n])
    return pack(spec, value)[off:off + n]


def _write(spec: Spec, get: Callable[[], Any], put: Callable[[Any], None], off: int,
           data: bytes) -> None:
    """Write ``data`` at ``off`` of the byte image of the value ``get()``: into the
    elements and fields it covers, each unpacked back and stored."""
    kind = spec[0]
    if kind == "A":
        lst = get()
        esize = size_of(spec[1])
        k, pos, done = off // esize, off % esize, 0
        while done < len(data):
            part = data[done:done + esize - pos]
            _write(spec[1], partial(getitem, lst, k), partial(setitem, lst, k), pos, part)
            done += len(part)
            k, pos = k + 1, 0
        return
    if kind == "R":
        obj = get()
        for attr, foff, fspec in _struct_layout(spec)[0]:
            fsize = size_of(fspec)
            lo, hi = max(off, foff), min(off + len(data), foff + fsize)
            if lo < hi:
                _write(fspec, partial(getattr, obj, attr), partial(setattr, obj, attr),
                       lo - foff, data[lo - off:hi - off])
        return  # padding bytes hold nothing
    if kind == "U":
        get().raw[off:off + len(data)] = data
        return
    image = bytearray(pack(spec, get()))
    image[off:off + len(data)] = data
    put(unpack(spec, bytes(image)))


# -- what the generated code calls ----------------------------------------------------


def address(holder: Any, key: Any, kind: int, spec: Spec, start: int = 0) -> Pointer:
    """``ADR(x)`` / ``REF= x``: a pointer to ``x``, ``start`` bytes into its root (an
    array element: into the whole array)."""
    return Pointer(holder, key, kind, spec, start)


def load(p: Any, want: Spec) -> Any:
    """``p^`` of an elementary (or pointer) type ``want``."""
    p = _check(p, size_of(want))
    found = _locate(p, want)
    if found is not None:
        return found[0]()
    if want[0] in ("P", "O"):
        raise PointerFault(f"no {'pointer' if want[0] == 'P' else want[1]} at offset "
                           f"{p.offset}")
    return unpack(want, _read(p.spec, p.root_get(), p.offset, size_of(want)))


def store(p: Any, want: Spec, value: Any) -> None:
    """``p^ := value`` of an elementary (or pointer) type ``want``."""
    p = _check(p, size_of(want))
    found = _locate(p, want)
    if found is not None:
        _, put, have = found
        put(value[:have[1]] if have[0] == "S" else value)
        return
    if want[0] in ("P", "O"):
        raise PointerFault(f"no pointer at offset {p.offset}")
    _write(p.spec, p.root_get, p.root_set, p.offset, pack(want, value))


def aggregate(p: Any, want: Spec) -> Any:
    """``p^`` of a struct or FB type: the object there (a struct read as bytes of
    something else is not supported)."""
    p = _check(p, size_of(want))
    found = _locate(p, want)
    if found is None:
        raise PointerFault(f"no {want[1]} at offset {p.offset} of {p.spec[0]}-data")
    return found[0]()


class ArrayView:
    """``p^`` of an ``ARRAY[..] OF T``: indexed as the compiled code indexes a list (from
    0), each element read and written at its offset and checked there, so a
    ``POINTER TO ARRAY[0..32000] OF BYTE`` over a STRING(10) reaches its 11 bytes."""

    __slots__ = ("count", "elem", "esize", "p")

    def __init__(self, p: Pointer, elem: Spec, count: int) -> None:
        self.p, self.elem, self.count = p, elem, count
        self.esize = size_of(elem)

    def _at(self, k: int) -> Pointer:
        if not 0 <= k < self.count:
            raise IndexError(f"index {k} outside the pointed-to array")
        p = self.p
        return Pointer(p.holder, p.key, p.kind, p.spec, p.offset + k * self.esize)

    def __getitem__(self, k: Any) -> Any:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(self.count))]
        return deref(self._at(k), self.elem)

    def __setitem__(self, k: Any, value: Any) -> None:
        if isinstance(k, slice):
            for i, v in zip(range(*k.indices(self.count)), value, strict=False):
                self[i] = v
            return
        if self.elem[0] in ("A", "R"):
            raise PointerFault("cannot replace an aggregate element through a pointer")
        store(self._at(k), self.elem, value)

    def __len__(self) -> int:
        return self.count

    def __iter__(self) -> Iterator[Any]:
        return (self[i] for i in range(self.count))

    def __deepcopy__(self, memo: dict[int, Any]) -> list[Any]:
        import copy
        return [copy.deepcopy(v, memo) for v in self]


def view(p: Any, want: Spec) -> ArrayView:
    """``p^`` of an array type."""
    if not isinstance(p, Pointer):
        raise PointerFault("dereference of a null pointer (0)")
    return ArrayView(p, want[1], int(want[2]))


def deref(p: Any, want: Spec) -> Any:
    """``p^`` of any layout: a value, an :class:`ArrayView` or the struct object."""
    kind = want[0]
    if kind == "A":
        return view(p, want)
    if kind in ("R", "O"):
        return aggregate(p, want)
    return load(p, want)


def offset(p: Any, n: int) -> Pointer:
    """``p + n`` (bytes, as TwinCAT counts pointer arithmetic)."""
    if not isinstance(p, Pointer):
        raise PointerFault("arithmetic on a null pointer (0)")
    return Pointer(p.holder, p.key, p.kind, p.spec, p.offset + int(n))


def difference(a: Any, b: Any) -> int:
    """``a - b`` of two pointers into the same root, in bytes."""
    if not isinstance(a, Pointer) or not isinstance(b, Pointer):
        raise PointerFault("difference with a null pointer (0)")
    if a.holder is not b.holder or a.key != b.key:
        raise PointerFault("difference of pointers into different variables")
    return a.offset - b.offset


def is_valid(p: Any) -> bool:
    """``__ISVALIDREF(r)``: whether the reference holds a location."""
    return isinstance(p, Pointer)


def read_bytes(p: Any, n: int) -> bytes:
    """``n`` bytes of the image at ``p`` (MEMCPY's source, MEMCMP)."""
    p = _check(p, n)
    return _read(p.spec, p.root_get(), p.offset, n) if n else b""


def write_bytes(p: Any, data: bytes) -> None:
    """Write ``data`` at ``p`` into the fields it covers."""
    p = _check(p, len(data))
    if data:
        _write(p.spec, p.root_get, p.root_set, p.offset, data)


def memcpy(dest: Any, src: Any, n: int) -> Any:
    """``MEMCPY(destAddr, srcAddr, n)``: copies n bytes (overlap as memmove); gives
    ``destAddr``."""
    write_bytes(dest, read_bytes(src, int(n)))
    return dest


def memset(dest: Any, fill: int, n: int) -> Any:
    """``MEMSET(destAddr, fillByte, n)``; gives ``destAddr``."""
    write_bytes(dest, bytes([int(fill) & 0xFF]) * int(n))
    return dest


def memcmp(a: Any, b: Any, n: int) -> int:
    """``MEMCMP(pBuf1, pBuf2, n)``: 0 when equal, else -1 or 1 as the first differing
    byte of ``a`` is lower or higher (bytes unsigned)."""
    x, y = read_bytes(a, int(n)), read_bytes(b, int(n))
    return 0 if x == y else (-1 if x < y else 1)
