"""Reading a file named in a project with a size cap, before any of it is parsed.

A project names other files (a base project, parameter files, register maps, EDS
files). Each is read through :func:`read_bounded`, so that a wrong or hostile path
(``/dev/zero``, a FIFO, a multi-gigabyte log) costs at most the cap in memory and
never blocks, and the error names the file without quoting what is in it.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path


class FileRefused(ValueError):
    """The file is not a regular file, or is larger than the cap.

    Its message names the file and the reason, never the file's contents.
    """


def read_bounded(path: str | Path, max_bytes: int, what: str = "a file") -> bytes:
    """Read a whole regular file of at most ``max_bytes`` bytes.

    The size is checked on the open file before reading, and the read itself stops
    after ``max_bytes + 1`` bytes, so a file that grows meanwhile or reports size 0
    (``/proc``) is still bounded.

    Parameters
    ----------
    path
        The file.
    max_bytes
        Largest accepted size in bytes.
    what
        What the file should be, for messages (``"an EDS file"``).

    Raises
    ------
    FileRefused
        For a device, FIFO, socket or folder, or a file larger than ``max_bytes``.
    OSError
        When the file cannot be opened or read.
    """
    p = Path(path)
    # O_NONBLOCK: opening a FIFO must not wait for a writer; the fstat below refuses it.
    fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FileRefused(f"expected {what}, found {_kind(info.st_mode)} {str(p)!r}")
        if info.st_size > max_bytes:
            raise FileRefused(f"expected {what} of at most {_size(max_bytes)}, found "
                              f"{str(p)!r} of {_size(info.st_size)}")
        chunks: list[bytes] = []
        total = 0
        while total <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > max_bytes:
            raise FileRefused(f"expected {what} of at most {_size(max_bytes)}, found "
                              f"{str(p)!r} larger")
        return b"".join(chunks)
    finally:
        os.close(fd)


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "the folder"
    if stat.S_ISFIFO(mode):
        return "the pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "the device"
    if stat.S_ISSOCK(mode):
        return "the socket"
    return "the special file"


def _size(n: int) -> str:
    if n >= 1 << 20:
        return f"{n / (1 << 20):.1f} MiB"
    if n >= 1 << 10:
        return f"{n / (1 << 10):.1f} KiB"
    return f"{n} bytes"
