"""Resolve a block ``type:`` from the project to a FunctionBlock class."""

from __future__ import annotations

from pathlib import Path

from runtime.function_block import FunctionBlock
from runtime.import_path import import_attribute

#: Prefix of a block type compiled from Structured Text: ``st:logic/file.st:FB_Name``.
ST_PREFIX = "st:"


def resolve_block_type(name: str, base_dir: Path | None = None,
                       st_sources: list[Path] | None = None,
                       st_namespaces: dict[str, str] | None = None) -> type[FunctionBlock]:
    """An IEC standard block name (``TON``), a PLCopen motion block (``MC_Power``),
    ``package.module:ClassName``,
    ``st:path/file.st:FB_Name`` or the name of a FUNCTION_BLOCK in ``st_sources``.

    Parameters
    ----------
    name
        The ``type:`` text of the block.
    base_dir
        Folder that ``st:`` paths are relative to (the project's).
    st_sources
        The project's ``st_sources`` files, compiled together with an ``st:`` file.
    st_namespaces
        The library namespace of those of them that come from ``st_libraries``.

    Raises
    ------
    ValueError
        Saying what was expected and what was found.
    io_config.structured_text.errors.StCompileError
        When the ST sources do not compile (every issue, ``FILE:LINE:COL: message``).
    """
    from function_blocks.motion import MOTION_BLOCKS
    from function_blocks.standard import STANDARD_BLOCKS

    if name in STANDARD_BLOCKS:
        return STANDARD_BLOCKS[name]
    if name in MOTION_BLOCKS:
        return MOTION_BLOCKS[name]
    if name.startswith(ST_PREFIX):
        return _st_block(name[len(ST_PREFIX):], base_dir or Path.cwd(), st_sources or [],
                         st_namespaces or {})
    if ":" not in name and st_sources:
        from io_config.structured_text.st_library import load_library
        try:
            return load_library(st_sources, st_namespaces).block(name)
        except KeyError as err:
            raise ValueError(f"expected a standard block, 'package.module:ClassName', "
                             f"'st:FILE.st:FB_NAME' or a FUNCTION_BLOCK of st_sources: "
                             f"{err.args[0]}") from None
    if ":" not in name:
        known = ", ".join(sorted(STANDARD_BLOCKS))
        raise ValueError(f"expected a standard block ({known}), a motion block (MC_Power, "
                         f"MC_MoveAbsolute, ...) or 'package.module:ClassName', found {name!r}")
    cls = import_attribute(name)
    if not (isinstance(cls, type) and issubclass(cls, FunctionBlock)):
        raise ValueError(f"{name!r} is not a runtime.function_block.FunctionBlock subclass")
    return cls


def _st_block(spec: str, base_dir: Path, st_sources: list[Path],
              st_namespaces: dict[str, str]) -> type[FunctionBlock]:
    from io_config.structured_text.st_library import load_library

    file, sep, fb_name = spec.rpartition(":")
    if not sep or not file or not fb_name:
        raise ValueError(f"expected 'st:FILE.st:FB_NAME', found {ST_PREFIX + spec!r}")
    path = Path(file) if Path(file).is_absolute() else base_dir / file
    if not path.is_file():
        raise ValueError(f"no ST file {str(path)!r}")
    files = [path, *(p for p in st_sources if p.resolve() != path.resolve())]
    try:
        return load_library(files, st_namespaces).block(fb_name)
    except KeyError as err:
        raise ValueError(str(err.args[0])) from None
