"""A loaded project sent from the online change's child process to the PLC's process.

The child (:mod:`tools.run.online_change_child`) loads and checks the changed project;
the PLC's process gets the result as :mod:`pickle` data instead of loading it again
(reading the YAML, the EDS files of the device checks, the checks themselves: a few
hundred ms of Python that would hold the interpreter lock the cycle needs). The classes
compiled from ST live in generated modules that cannot be imported: they travel as
references (module name, class name) to the libraries the child also sends
(:mod:`io_config.structured_text.prebuilt`), which the PLC's process executes first.
Everything else pickles as it is, the project's own Python block classes by their
module (which the PLC's process has reloaded when its file changed).
"""

from __future__ import annotations

import io
import pickle
import types
from typing import Any

from io_config.project import Project

_ST_MODULE = "st_generated_"


class _ProjectPickler(pickle.Pickler):
    def persistent_id(self, obj: Any) -> Any:
        module = getattr(obj, "__module__", None)
        # Classes and functions only: an instance's __module__ is its class's.
        if isinstance(module, str) and module.startswith(_ST_MODULE) and isinstance(
                obj, type | types.FunctionType):
            return ("st", module, obj.__qualname__)
        return None


class _ProjectUnpickler(pickle.Unpickler):
    def __init__(self, data: bytes, namespaces: dict[str, dict[str, Any]]) -> None:
        super().__init__(io.BytesIO(data))
        self._namespaces = namespaces

    def persistent_load(self, pid: Any) -> Any:
        _, module, qualname = pid
        target: Any = self._namespaces.get(module)
        if target is None:
            raise pickle.UnpicklingError(f"no ST library {module} for {qualname}")
        head, *rest = qualname.split(".")
        obj = target.get(head)
        for part in rest:
            obj = getattr(obj, part, None)
        if obj is None:
            raise pickle.UnpicklingError(f"no {qualname} in the ST library {module}")
        return obj


def dump_project(project: Project) -> bytes | None:
    """``project`` as bytes, or None when something in it does not pickle."""
    buffer = io.BytesIO()
    try:
        _ProjectPickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(project)
    except (pickle.PicklingError, TypeError, AttributeError, RecursionError):
        return None
    return buffer.getvalue()


def load_project_dump(data: bytes, namespaces: dict[str, dict[str, Any]]) -> Project:
    """The project :func:`dump_project` wrote; ``namespaces``: the executed ST
    libraries' module globals by module name.

    Raises
    ------
    ValueError
        ``data`` is not a project, or names an ST class the libraries lack.
    """
    try:
        project = _ProjectUnpickler(data, namespaces).load()
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError,
            IndexError, ValueError) as err:
        raise ValueError(f"not a loaded project: {err}") from err
    if not isinstance(project, Project):
        raise ValueError(f"not a loaded project: {type(project).__name__}")
    return project
