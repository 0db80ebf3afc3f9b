"""Host side of the Tc2_System file blocks of the ST platform library
(io_config/platform/tc2/file_blocks.st): files on the local file system, only under one
allowed folder.

Paths are taken relative to that folder (``\\`` counts as ``/``); a path that leads
outside it (``..``, an absolute path elsewhere, a drive letter) is refused with
ADS error 1796 "reading/writing not permitted". Errors are returned as ADS return codes
(Infosys, "ADS Return Codes": 1804 not found, 1803 invalid parameter, 1792 device
error; 1795 "invalid or unknown file handle", as Tc2_System's FB_EOF page lists it),
never raised: the blocks report them on ``bError``/``nErrId``.

The folder is ``PLC_ST_FILE_ROOT`` when set, else ``capsule-plc-files`` in the system's
temporary folder; :func:`set_file_root` changes it (tests, ``plc st test``).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import IO

from function_blocks.st_runtime.pointers import PointerFault, read_bytes, write_bytes
from runtime.function_block import CycleContext

ERR_DEVICE = 1792  # 0x700 device error (an OSError other than the ones below)
ERR_INVALID_HANDLE = 1795  # 0x703 invalid or unknown file handle
ERR_NOT_PERMITTED = 1796  # 0x704 reading/writing not permitted (outside the folder)
ERR_INVALID_PARAM = 1803  # 0x70B invalid parameter (bad mode, bad buffer)
ERR_NOT_FOUND = 1804  # 0x70C not found (files, ...)

# FOPEN_MODE* bits (Infosys, Tc2_System, FB_FileOpen).
_READ, _WRITE, _APPEND, _PLUS = 0x01, 0x02, 0x04, 0x08

_root: Path | None = None
_open: dict[int, IO[bytes]] = {}


def file_root() -> Path:
    """The folder the file blocks may use (made when a file in it is opened to write)."""
    if _root is not None:
        return _root
    env = os.environ.get("PLC_ST_FILE_ROOT")
    return Path(env) if env else Path(tempfile.gettempdir()) / "capsule-plc-files"


def set_file_root(folder: str | Path | None) -> None:
    """Allow the file blocks ``folder`` (None: back to the default)."""
    global _root
    _root = Path(folder) if folder is not None else None


def resolve(path_name: str) -> Path | None:
    """The file ``path_name`` names under the allowed folder, or None when outside."""
    text = path_name.replace("\\", "/")
    if not text or (len(text) > 1 and text[1] == ":"):
        return None  # a Windows drive: outside the folder
    root = file_root().resolve()
    target = Path(text) if text.startswith("/") else root / text
    target = target.resolve()
    return target if target.is_relative_to(root) and target != root else None


def _mode(n_mode: int) -> str | None:
    base = {_READ: "r", _WRITE: "w", _APPEND: "a"}.get(n_mode & (_READ | _WRITE | _APPEND))
    if base is None:
        return None
    return base + ("+" if n_mode & _PLUS else "") + "b"


def open_file(ctx: CycleContext, path_name: str, n_mode: int) -> int:
    """``FB_FileOpen``'s work: a handle (1..65535), or minus an ADS error code."""
    target = resolve(path_name)
    if target is None:
        return -ERR_NOT_PERMITTED
    mode = _mode(int(n_mode))
    if mode is None:
        return -ERR_INVALID_PARAM
    handle = next((h for h in range(1, 65536) if h not in _open), 0)
    if not handle:
        return -ERR_DEVICE
    try:
        if not mode.startswith("r"):
            target.parent.mkdir(parents=True, exist_ok=True)
        _open[handle] = open(target, mode)  # noqa: SIM115 - held until FB_FileClose
    except FileNotFoundError:
        return -ERR_NOT_FOUND
    except OSError:
        return -ERR_DEVICE
    return handle


def close_file(ctx: CycleContext, handle: int) -> int:
    """``FB_FileClose``'s work: 0, or an ADS error code."""
    f = _open.pop(int(handle), None)
    if f is None:
        return ERR_INVALID_HANDLE
    try:
        f.close()
    except OSError:
        return ERR_DEVICE
    return 0


def write_file(ctx: CycleContext, handle: int, buffer: object, length: int) -> int:
    """``FB_FileWrite``'s work: the bytes written, or minus an ADS error code."""
    f = _open.get(int(handle))
    if f is None:
        return -ERR_INVALID_HANDLE
    try:
        data = read_bytes(buffer, int(length))
    except PointerFault:
        return -ERR_INVALID_PARAM
    try:
        return f.write(data)
    except OSError:
        return -ERR_DEVICE


def read_file(ctx: CycleContext, handle: int, buffer: object, length: int) -> int:
    """``FB_FileRead``'s work: up to ``length`` bytes into ``buffer``; the bytes read
    (fewer at the end of the file), or minus an ADS error code."""
    f = _open.get(int(handle))
    if f is None:
        return -ERR_INVALID_HANDLE
    try:
        data = f.read(int(length))
    except OSError:
        return -ERR_DEVICE
    try:
        write_bytes(buffer, data)
    except PointerFault:
        return -ERR_INVALID_PARAM
    return len(data)


def puts_file(ctx: CycleContext, handle: int, line: str) -> int:
    """``FB_FilePuts``'s work: the string written as it is; 0, or an ADS error code."""
    f = _open.get(int(handle))
    if f is None:
        return ERR_INVALID_HANDLE
    try:
        f.write(line.encode("cp1252", errors="replace"))
    except OSError:
        return ERR_DEVICE
    return 0


def delete_file(ctx: CycleContext, path_name: str) -> int:
    """``FB_FileDelete``'s work: 0, or an ADS error code."""
    target = resolve(path_name)
    if target is None:
        return ERR_NOT_PERMITTED
    try:
        target.unlink()
    except FileNotFoundError:
        return ERR_NOT_FOUND
    except OSError:
        return ERR_DEVICE
    return 0


def close_all() -> None:
    """Close every file the blocks left open (end of a run, tests)."""
    for f in _open.values():
        f.close()
    _open.clear()
