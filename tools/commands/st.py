"""``plc st show FILE.st:POU``: print the Python generated from one ST POU, and
``plc st check FILE.st ...``: compile ST files alone, every error as FILE:LINE:COL."""

from __future__ import annotations

import argparse
from pathlib import Path

from runtime.errors import PlcError


def st_show(args: argparse.Namespace) -> int:
    """Print the generated Python of ``FILE.st:POU`` (the whole module without ``:POU``).

    Raises
    ------
    StCompileError
        When the file does not compile.
    PlcError
        When the POU is not in the file.
    """
    from io_config.structured_text.st_library import load_library

    file, sep, pou = str(args.target).rpartition(":")
    if not sep or not file or "/" in pou or pou.endswith(".st"):
        file, pou = str(args.target), ""
    lib = load_library([Path(file), *(Path(p) for p in args.with_files)])
    if not pou:
        print(lib.source, end="")
        return 0
    text = lib.pou_sources.get(pou.upper())
    if text is None:
        known = ", ".join(sorted(lib.names.get(k, k) for k in lib.pou_sources))
        raise PlcError(f"no POU {pou!r} in {file}; found: {known}")
    print(text, end="")
    return 0


def st_check(args: argparse.Namespace) -> int:
    """Compile ST files together; print a one-line summary.

    Raises
    ------
    StCompileError
        With every problem, ``FILE:LINE:COL: message``.
    """
    from io_config.structured_text.st_library import load_library

    lib = load_library([Path(p) for p in args.files])
    print(f"{len(args.files)} file(s): {len(lib.blocks)} function block(s), "
          f"{len(lib.functions)} function(s) compiled")
    return 0
