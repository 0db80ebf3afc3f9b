"""The ``force`` annotations: ``force: allowed`` on variables a device declares.

A drive's command variables (``<device>.<drive>.enable``, ``target_position``,
``fault_reset``: its controlword and target) are declared by the device, not in
``variables``; forcing them is refused unless the project permits it, which it does
with an entry of only ``force: allowed`` (and optionally ``description``) under the
variable's name::

    variables:
      winches.w1.target_position: {force: allowed}

A declared variable takes ``force: allowed`` in its own entry.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from io_config.checks.context import CheckContext
from io_config.project_schema import VARIABLE, default_of

ANNOTATION_KEYS = frozenset({"force", "description"})
"""The keys an entry without ``type`` may hold."""


def is_force_annotation(spec: Mapping[str, Any]) -> bool:
    """Whether a ``variables`` entry only annotates a device's variable (no ``type``).

    The schema pass filled in the defaults (``area``, ``writable``, ``retain``): a key
    at its default counts as not given.
    """
    if "type" in spec or "force" not in spec:
        return False
    return all(key in ANNOTATION_KEYS or value == _default(key)
               for key, value in spec.items())


def _default(key: str) -> Any:
    try:
        return default_of(VARIABLE, key)
    except (KeyError, TypeError):
        return _NO_DEFAULT


_NO_DEFAULT = object()


def check_force_annotations(ctx: CheckContext) -> None:
    """Mark the device variables the ``variables`` section permits forcing.

    Run after the devices declared theirs. An annotation of a name no device declares
    is reported at its entry.

    Parameters
    ----------
    ctx
        The shared check state; sets ``force_allowed`` on ``ctx.variables``.
    """
    for name, spec in ctx.data.get("variables", {}).items():
        if not isinstance(spec, Mapping) or not is_force_annotation(spec):
            continue
        path = ("variables", name)
        var = ctx.variables.get(name)
        if var is None or ctx.var_paths.get(name) == path:
            ctx.diag.add(path, f"expected a 'type' (a new variable) or the name of a "
                               f"variable a device declares; no device declares {name!r}")
            continue
        var.force_allowed = spec.get("force") == "allowed"
