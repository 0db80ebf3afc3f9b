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
            return ("st", module, _global_name(obj) or obj.__qualname__)
        return None


def _global_name(obj: type | types.FunctionType) -> str | None:
    """The generated module's name for ``obj`` (a class is named ``_fb_NAME`` there,
    its ``__qualname__`` is the POU's declared name)."""
    if isinstance(obj, types.FunctionType):
        namespace: dict[str, Any] | None = obj.__globals__
    else:
        namespace = next((f.__globals__ for f in vars(obj).values()
                          if isinstance(f, types.FunctionType)), None)
    if namespace is None:
        return None
    return next((name for name, value in namespace.items() if value is obj), None)


class _ProjectUnpickler(pickle.Unpickler):
    def __init__(self, data: bytes, namespaces: dict[str, dict[str, Any]]) -> None:
        super().__init__(io.BytesIO(data))
        self._namespaces = namespaces

    def persistent_load(self, pid: Any) -> Any:
        _, module, name = pid
        namespace = self._namespaces.get(module)
        if namespace is None:
            raise pickle.UnpicklingError(f"no ST library {module} for {name}")
        obj = namespace.get(name)
        if obj is None:  # not a module-level name: a class or function's __qualname__
            obj = next((v for v in namespace.values() if isinstance(
                v, type | types.FunctionType) and v.__qualname__ == name), None)
        if obj is None:
            raise pickle.UnpicklingError(f"no {name} in the ST library {module}")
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
