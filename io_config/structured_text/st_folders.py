"""ST sources given as folders: a project's files, a TwinCAT PLC project, a library.

A folder stands for every ST file under it (``.st``, ``.TcPOU``, ``.TcDUT``,
``.TcGVL``, ``.TcIO``), in sorted order. A library folder also gives its POUs a
namespace (``TcUnit.FB_TestSuite``): the ``DefaultNamespace`` of the ``.plcproj`` file
under it, else the folder's name.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

ST_SUFFIXES = (".st", ".TcPOU", ".TcDUT", ".TcGVL", ".TcIO")


@dataclass
class StLibraryFolder:
    """A library: its folder, its namespace and its ST files."""

    folder: Path
    namespace: str
    files: list[Path] = field(default_factory=list)


def st_files(path: str | Path) -> list[Path]:
    """The ST files a path names: the file itself, or those under a folder.

    Raises
    ------
    ValueError
        For a path that does not exist, or a folder without ST files.
    """
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise ValueError(f"{p}: no such file or folder")
    found = sorted(f for f in p.rglob("*") if f.suffix in ST_SUFFIXES and f.is_file())
    if not found:
        raise ValueError(f"{p}: no ST files ({', '.join(ST_SUFFIXES)}) in the folder")
    return found


def library_namespace(folder: Path) -> str:
    """The namespace of a library folder: its ``.plcproj``'s ``DefaultNamespace``
    (the first ``.plcproj`` found, nearest first), else the folder's name."""
    projects = sorted(folder.rglob("*.plcproj"), key=lambda f: (len(f.parts), str(f)))
    for project in projects:
        try:
            root = ET.parse(project).getroot()
        except (ET.ParseError, OSError):
            continue
        for element in root.iter():
            if element.tag.rsplit("}", 1)[-1] == "DefaultNamespace" and (
                    element.text or "").strip():
                return (element.text or "").strip()
    return folder.resolve().name


def library_folder(path: str | Path) -> StLibraryFolder:
    """The library a folder holds.

    Raises
    ------
    ValueError
        For a path that is no folder, or one without ST files.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise ValueError(f"{folder}: a library is a folder, and there is none here")
    return StLibraryFolder(folder, library_namespace(folder), st_files(folder))
