"""Retain variables: values that survive a stop, a SIGKILL and a power cut.

As TwinCAT's PERSISTENT and CODESYS's RETAIN PERSISTENT: the chosen variables and
block parameters are restored before the first cycle of the next run.

Storage is two slot files beside each other, ``FILE.0`` and ``FILE.1``. Each write
goes, whole, to the slot that does not hold the newest state, and is fsync'ed (and the
folder, the first time), so at any instant at least one slot holds a complete state.
A slot is::

    b"PLCRETAIN1\\n"  magic
    uint64 BE       sequence number, +1 per write
    uint32 BE       payload length (bytes)
    uint32 BE       CRC-32 of the payload
    payload         UTF-8 JSON: {"project", "saved_time_s", "items": {name: item}}

and an item is ``{"kind": "variable"|"param", "type": "LREAL", "shape": [..], "value"}``.
Loading reads both slots and takes the valid one with the higher sequence number; a
torn or corrupt slot (short, bad magic, bad CRC, bad JSON) is reported and skipped.

The cycle thread only copies the retained values into a hand-off (a few Python
objects, every ``interval_s`` of PLC time); a writer thread encodes, writes and
fsyncs them. A stop writes the final state synchronously.
"""

from __future__ import annotations

import json
import math
import os
import struct
import threading
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from runtime.errors import PlcError
from runtime.faults import Fault, Severity
from runtime.function_block import FunctionBlock
from runtime.iec_types import IecType
from runtime.process_image import ProcessImage, Variable

MAGIC = b"PLCRETAIN1\n"
_HEADER = struct.Struct(">QII")
SLOTS = 2


class RetainKind(Enum):
    """What a retained item is."""

    VARIABLE = "variable"
    PARAM = "param"


class RetainError(PlcError):
    """The retain file cannot be written (folder missing, disk full, no permission)."""


@dataclass(frozen=True)
class RetainItem:
    """One retained value's identity: its name, kind, IEC type and shape."""

    name: str
    kind: RetainKind
    iec_type: IecType
    shape: tuple[int, ...]


@dataclass
class SlotState:
    """What one slot holds, as loaded.

    Attributes
    ----------
    path
        The slot file.
    sequence
        Write number (0 when the slot is empty or invalid).
    payload
        The decoded JSON payload, or None.
    problem
        Why the slot is unusable (missing, torn, corrupt), or "".
    """

    path: Path
    sequence: int = 0
    payload: dict[str, Any] | None = None
    problem: str = ""


def slot_paths(file: Path) -> list[Path]:
    """The two slot files of a retain file name."""
    return [file.with_name(f"{file.name}.{i}") for i in range(SLOTS)]


def read_slot(path: Path) -> SlotState:
    """Read and check one slot file; never raises for what is in the file."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return SlotState(path, problem="missing")
    except OSError as err:
        return SlotState(path, problem=f"unreadable: {err.strerror}")
    head = len(MAGIC) + _HEADER.size
    if len(data) < head or not data.startswith(MAGIC):
        return SlotState(path, problem="not a retain slot (bad magic or shorter than its "
                                       "header): torn or foreign")
    sequence, length, crc = _HEADER.unpack_from(data, len(MAGIC))
    payload = data[head:]
    if len(payload) != length:
        return SlotState(path, problem=f"truncated: {len(payload)} of {length} payload bytes")
    if zlib.crc32(payload) != crc:
        return SlotState(path, problem="CRC mismatch: corrupt")
    try:
        decoded = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return SlotState(path, problem="payload is not valid JSON")
    if not isinstance(decoded, dict) or not isinstance(decoded.get("items"), dict):
        return SlotState(path, problem="payload has no items")
    return SlotState(path, int(sequence), decoded)


def encode_slot(sequence: int, payload: dict[str, Any]) -> bytes:
    """One slot file's bytes."""
    body = json.dumps(payload, separators=(",", ":"), allow_nan=True).encode("utf-8")
    return MAGIC + _HEADER.pack(sequence, len(body), zlib.crc32(body)) + body


def newest(file: Path) -> tuple[SlotState | None, list[SlotState]]:
    """The newest valid slot of a retain file (or None) and both slots as read."""
    slots = [read_slot(p) for p in slot_paths(file)]
    valid = [s for s in slots if s.payload is not None]
    return (max(valid, key=lambda s: s.sequence) if valid else None), slots


def _write_durably(path: Path, data: bytes, new_dir_entry: bool) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)
    if new_dir_entry:
        # A new file's name lives in the folder: make that durable too.
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


def _to_json(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass
class RetainStore:
    """The retained items of one PLC and their storage.

    Parameters
    ----------
    file
        Retain file name; the slots are ``FILE.0`` and ``FILE.1``.
    items
        What is retained.
    interval_s
        Least PLC time between two writes (s).
    project
        Project name, stored for ``plc retain show``.
    """

    file: Path
    items: list[RetainItem]
    interval_s: float = 1.0
    project: str = ""
    writes: int = 0
    write_ms_last: float = 0.0
    write_ms_max: float = 0.0
    _sequence: int = 0
    _slot_exists: list[bool] = field(default_factory=lambda: [False] * SLOTS)
    _last_capture_s: float = -math.inf
    _pending: tuple[float, dict[str, Any]] | None = None
    _cond: threading.Condition = field(default_factory=threading.Condition)
    _thread: threading.Thread | None = None
    _closing: bool = False
    _report: Callable[[Fault], None] | None = None
    _getters: list[tuple[RetainItem, Callable[[], Any]]] = field(default_factory=list)

    # -- restore ---------------------------------------------------------------------

    def restore(self, image: ProcessImage, blocks: dict[str, FunctionBlock],
                report: Callable[[Fault], None]) -> int:
        """Load the newest valid slot into the variables and parameters (before cycle 1).

        Every problem is a fault, never an exception: a torn or corrupt slot is a
        WARNING (the other slot, or the initial values, are used); an item renamed,
        retyped or resized since it was saved is a WARNING naming it and is not
        restored; a parameter value the block now refuses is a WARNING.

        Returns
        -------
        int
            Items restored.
        """
        self._report = report
        self._bind(image, blocks)
        best, slots = newest(self.file)
        for i, slot in enumerate(slots):
            self._slot_exists[i] = slot.problem != "missing"
            if slot.problem and slot.problem != "missing":
                report(Fault("retain", "retain_slot_invalid",
                             f"{slot.path}: {slot.problem}; "
                             + ("using the other slot" if best is not None
                                else "using the initial values"), Severity.WARNING))
        if best is None or best.payload is None:
            if all(s.problem == "missing" for s in slots):
                report(Fault("retain", "retain_empty", f"no retain file {self.file}.0/.1 yet; "
                             "initial values", Severity.INFO))
            return 0
        self._sequence = best.sequence
        saved: dict[str, Any] = best.payload["items"]
        restored = 0
        for item in self.items:
            entry = saved.get(item.name)
            problem = _mismatch(item, entry)
            if problem:
                report(Fault("retain", "retain_mismatch", f"{item.name}: {problem}; initial "
                             "value kept", Severity.WARNING))
                continue
            assert isinstance(entry, dict)
            try:
                self._apply(item, entry["value"], image, blocks)
            except (ValueError, TypeError, OverflowError) as err:
                report(Fault("retain", "retain_refused", f"{item.name}: saved value refused "
                             f"({err}); initial value kept", Severity.WARNING))
                continue
            restored += 1
        for name in saved:
            if name not in {i.name for i in self.items}:
                report(Fault("retain", "retain_mismatch", f"{name}: in the retain file but "
                             "no longer retained by the project; ignored", Severity.WARNING))
        return restored

    @staticmethod
    def _apply(item: RetainItem, value: Any, image: ProcessImage,
               blocks: dict[str, FunctionBlock]) -> None:
        if item.kind is RetainKind.VARIABLE:
            var = image[item.name]
            var.set(_checked_for(var, value), var.quality, 0.0)
        else:
            bname, _, pname = item.name.rpartition(".")
            block = blocks[bname]
            block.set_param(pname, block.validate_param(pname, value))

    def rebind(self, image: ProcessImage, blocks: dict[str, FunctionBlock]) -> None:
        """Capture from these variables and block instances from now on (the switch of
        an online change; the retained items themselves do not change online)."""
        self._bind(image, blocks)

    def _bind(self, image: ProcessImage, blocks: dict[str, FunctionBlock]) -> None:
        getters: list[tuple[RetainItem, Callable[[], Any]]] = []
        for item in self.items:
            if item.kind is RetainKind.VARIABLE:
                var = image[item.name]
                getters.append((item, _variable_getter(var)))
            else:
                bname, _, pname = item.name.rpartition(".")
                getters.append((item, _param_getter(blocks[bname], pname)))
        self._getters = getters

    # -- capture (cycle thread) and write (writer thread) ---------------------------

    def due(self, time_s: float) -> bool:
        """True when ``interval_s`` of PLC time passed since the last capture."""
        return time_s - self._last_capture_s >= self.interval_s

    def capture(self, time_s: float) -> None:
        """Copy the retained values for the writer (cycle thread; no encoding, no I/O)."""
        values = {item.name: get() for item, get in self._getters}
        self._last_capture_s = time_s
        with self._cond:
            self._pending = (time_s, values)
            self._cond.notify()

    def start(self) -> None:
        """Start the writer thread (idempotent)."""
        if self._thread is None:
            self._closing = False
            self._thread = threading.Thread(target=self._writer, name="plc-retain",
                                            daemon=True)
            self._thread.start()

    def close(self, time_s: float) -> None:
        """Capture the final state, write it now, and stop the writer."""
        if self._getters:
            self.capture(time_s)
        thread, self._thread = self._thread, None
        with self._cond:
            self._closing = True
            self._cond.notify()
        if thread is not None:
            thread.join()
        self._flush()

    def _writer(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closing:
                    self._cond.wait()
                if self._closing:
                    return
            self._flush()

    def _flush(self) -> None:
        with self._cond:
            pending, self._pending = self._pending, None
        if pending is None:
            return
        time_s, values = pending
        try:
            self.write(time_s, values)
        except RetainError as err:
            if self._report is not None:
                self._report(Fault("retain", "retain_write_failed", str(err),
                                   Severity.WARNING, time_s))

    def write(self, time_s: float, values: dict[str, Any]) -> None:
        """Encode and durably write one state to the older slot.

        Raises
        ------
        RetainError
            When the slot cannot be written.
        """
        import time

        t0 = time.perf_counter()
        self._sequence += 1
        payload = {
            "project": self.project,
            "saved_time_s": round(time_s, 6),
            "items": {item.name: {"kind": item.kind.value, "type": item.iec_type.value,
                                  "shape": list(item.shape), "value": _to_json(values[item.name])}
                      for item in self.items if item.name in values},
        }
        index = self._sequence % SLOTS
        path = slot_paths(self.file)[index]
        try:
            if not self._slot_exists[index]:
                path.parent.mkdir(parents=True, exist_ok=True)
            _write_durably(path, encode_slot(self._sequence, payload),
                           not self._slot_exists[index])
        except OSError as err:
            raise RetainError(f"cannot write the retain slot {path}: {err.strerror}") from err
        self._slot_exists[index] = True
        self.writes += 1
        self.write_ms_last = (time.perf_counter() - t0) * 1e3
        self.write_ms_max = max(self.write_ms_max, self.write_ms_last)

    def status(self) -> dict[str, Any]:
        """JSON-friendly figures for the status and the report."""
        return {"file": str(self.file), "items": len(self.items), "writes": self.writes,
                "sequence": self._sequence, "interval_s": self.interval_s,
                "write_ms_last": round(self.write_ms_last, 3),
                "write_ms_max": round(self.write_ms_max, 3)}


def _variable_getter(var: Variable) -> Callable[[], Any]:
    if var.shape:
        return lambda: var.value.copy()
    return lambda: var.value


def _param_getter(block: FunctionBlock, name: str) -> Callable[[], Any]:
    def get() -> Any:
        value = block.__dict__[name]
        return value.copy() if isinstance(value, np.ndarray) else value

    return get


def _checked_for(var: Variable, value: Any) -> Any:
    if var.shape:
        arr = np.asarray(value, dtype=var.iec_type.dtype)
        if arr.shape != var.shape:
            raise ValueError(f"expected shape {var.shape}, found {arr.shape}")
        return arr
    coerced = var.iec_type.coerce(value)
    return coerced


def _mismatch(item: RetainItem, entry: Any) -> str:
    """Why a saved entry does not fit the item now, or ""."""
    if not isinstance(entry, dict) or "value" not in entry:
        return "not in the retain file (new, or renamed since it was saved)"
    if entry.get("kind") != item.kind.value:
        return f"saved as a {entry.get('kind')}, now a {item.kind.value}"
    if entry.get("type") != item.iec_type.value:
        return f"retyped from {entry.get('type')} to {item.iec_type.value}"
    if list(entry.get("shape", [])) != list(item.shape):
        return f"resized from {entry.get('shape')} to {list(item.shape)}"
    return ""


def items_for(image: ProcessImage, blocks: dict[str, FunctionBlock],
              variables: Iterable[str], params: Iterable[str]) -> list[RetainItem]:
    """The retain items of named variables and ``block.param`` parameters."""
    out = [RetainItem(n, RetainKind.VARIABLE, image[n].iec_type, image[n].shape)
           for n in variables]
    for name in params:
        bname, _, pname = name.rpartition(".")
        port = type(blocks[bname]).ports_of("param")[pname]
        shape = port.shape if port.shape is not None else np.shape(blocks[bname].__dict__[pname])
        out.append(RetainItem(name, RetainKind.PARAM, port.iec_type, tuple(shape)))
    return out
