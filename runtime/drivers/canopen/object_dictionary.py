"""Loading a device's EDS and resolving object references against it."""

from __future__ import annotations

import configparser
import io
from pathlib import Path

import canopen
from canopen.objectdictionary import ObjectDictionary, ODArray, ODRecord, ODVariable

from runtime.bounded_read import FileRefused, read_bounded
from runtime.errors import DriverError

ObjectRef = int | str
"""An object named by index (``0x6040``), by ``"0x607D.2"``/``"0x607Dsub2"``, by EDS
parameter name (``"Controlword"``) or by ``"Record name.Sub name"``."""


MAX_EDS_BYTES = 8 << 20
"""Largest EDS/DCF/EPF file read (8 MiB; drive EDS files are tens to hundreds of KB)."""

EDS_SUFFIXES = (".eds", ".dcf", ".epf")


def load_eds(path: str | Path, node_id: int) -> ObjectDictionary:
    """Parse an EDS/DCF file for one node.

    The file is read with a size cap before parsing, and messages name the file and
    the line but never quote its text (a wrong path may name any file).

    Raises
    ------
    DriverError
        When the file is missing, too large, or not a valid EDS.
    """
    p = Path(path)
    where = f"node {node_id}: EDS file {str(p)!r}"
    if p.suffix.lower() not in EDS_SUFFIXES:
        raise DriverError(f"{where}: expected a file named *.eds, *.dcf or *.epf")
    try:
        raw = read_bounded(p, MAX_EDS_BYTES, "an EDS file")
    except FileNotFoundError:
        raise DriverError(f"{where} not found") from None
    except FileRefused as err:
        raise DriverError(f"node {node_id}: {err}") from None
    except OSError as err:
        raise DriverError(f"{where}: cannot read: {err.strerror or err}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # CiA 306 EDS are ASCII; some vendors write Latin-1
    stream = io.StringIO(text)
    stream.name = str(p)  # canopen picks the format from the name's suffix
    try:
        return canopen.import_od(stream, node_id)
    except configparser.Error as err:
        raise DriverError(f"{where}: not a valid EDS: {_ini_problem(err)}") from None
    except Exception as err:  # the parser raises KeyError, ValueError, ... on odd content
        raise DriverError(f"{where}: not a valid EDS ({type(err).__name__} while reading "
                          "its objects)") from None


def _ini_problem(err: configparser.Error) -> str:
    """What is wrong with an INI file, by line number, without quoting the line."""
    if isinstance(err, configparser.MissingSectionHeaderError):
        return f"line {err.lineno} is not under a [section] header"
    if isinstance(err, configparser.ParsingError):
        lines = ", ".join(str(n) for n, _ in err.errors[:5])
        return f"line(s) {lines} are not 'key = value'"
    if isinstance(err, configparser.DuplicateSectionError):
        return f"a section is defined twice (line {err.lineno})"
    if isinstance(err, configparser.DuplicateOptionError):
        return f"a key is defined twice in one section (line {err.lineno})"
    return type(err).__name__


def _parse_index_text(text: str) -> tuple[int, int | None] | None:
    t = text.strip().lower()
    if not t.startswith("0x"):
        return None
    for sep in (".", "sub", ":"):
        if sep in t[2:]:
            head, _, tail = t.partition(sep) if sep != "." else t.rpartition(".")
            try:
                return int(head, 16), int(tail, 0)
            except ValueError:
                return None
    try:
        return int(t, 16), None
    except ValueError:
        return None


def describe(index: int, subindex: int) -> str:
    """``0x6040sub0`` style text used in error messages."""
    return f"0x{index:04X}sub{subindex}"


def find_variable(od: ObjectDictionary, index: int, subindex: int) -> ODVariable | None:
    """The variable at ``index``/``subindex``, or None when the EDS does not have it."""
    if index not in od:
        return None
    obj = od[index]
    if isinstance(obj, ODVariable):
        return obj if subindex == 0 else None
    if isinstance(obj, (ODRecord, ODArray)):
        try:
            var = obj[subindex]
        except (KeyError, IndexError):
            return None
        return var if isinstance(var, ODVariable) else None
    return None


def resolve_object(od: ObjectDictionary, ref: ObjectRef, node_id: int) -> ODVariable:
    """The variable an object reference names.

    A record or array named without subindex is not a variable and is refused.

    Raises
    ------
    DriverError
        Naming the node and the reference when the EDS has no such variable.
    """
    var: ODVariable | None = None
    if isinstance(ref, int) and not isinstance(ref, bool):
        var = find_variable(od, ref, 0)
        if ref in od and isinstance(od[ref], (ODRecord, ODArray)):
            raise DriverError(f"node {node_id}: 0x{ref:04X} is a record/array; "
                              f"name a subindex, e.g. '0x{ref:04X}.1'")
    elif isinstance(ref, str):
        parsed = _parse_index_text(ref)
        if parsed is not None:
            index, sub = parsed
            var = find_variable(od, index, 0 if sub is None else sub)
        else:
            try:
                obj = od[ref]
                var = obj if isinstance(obj, ODVariable) else None
            except KeyError:
                parent, dot, child = ref.rpartition(".")
                if dot:
                    try:
                        rec = od[parent]
                        if isinstance(rec, (ODRecord, ODArray)):
                            found = rec[child]
                            var = found if isinstance(found, ODVariable) else None
                    except KeyError:
                        var = None
    else:
        raise DriverError(f"node {node_id}: expected an object index or name, found {ref!r}")
    if var is None:
        shown = f"0x{ref:04X}" if isinstance(ref, int) else repr(ref)
        raise DriverError(f"node {node_id}: object {shown} is not in the EDS")
    return var
