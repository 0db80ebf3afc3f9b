"""Loading a device's EDS and resolving object references against it."""

from __future__ import annotations

from pathlib import Path

import canopen
from canopen.objectdictionary import ObjectDictionary, ODArray, ODRecord, ODVariable

from runtime.errors import DriverError

ObjectRef = int | str
"""An object named by index (``0x6040``), by ``"0x607D.2"``/``"0x607Dsub2"``, by EDS
parameter name (``"Controlword"``) or by ``"Record name.Sub name"``."""


def load_eds(path: str | Path, node_id: int) -> ObjectDictionary:
    """Parse an EDS/DCF file for one node.

    Raises
    ------
    DriverError
        When the file is missing or not a valid EDS.
    """
    p = Path(path)
    if not p.is_file():
        raise DriverError(f"node {node_id}: EDS file {str(p)!r} not found")
    try:
        return canopen.import_od(str(p), node_id)
    except Exception as err:  # the EDS parser raises configparser, ValueError, KeyError...
        raise DriverError(f"node {node_id}: cannot parse EDS {str(p)!r}: {err}") from err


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
        raise DriverError(f"node {node_id}: object {ref!r} is not in the EDS")
    return var
