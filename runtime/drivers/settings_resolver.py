"""Settings checked against a :mod:`runtime.schema` declaration, with defaults filled in.

The project loader checks YAML against the same schema and reports file:line:col;
this resolver is what a driver applies to the mapping it is given (from the loader, a
test or a script), so that a driver built without the loader is still checked and
sees every default.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.errors import ConfigError
from runtime.schema import AnyOf, ListOf, MapOf, Node, Record, Scalar


def resolve_settings(
    schema: Record, settings: Mapping[str, Any], where: str = ""
) -> dict[str, Any]:
    """Return ``settings`` with defaults filled in, every value checked.

    Parameters
    ----------
    schema
        The driver's declaration.
    settings
        The given mapping.
    where
        Key path prefix for messages (the device name).

    Raises
    ------
    ConfigError
        With one ``key.path: message`` issue per problem, all at once.
    """
    issues: list[str] = []
    out = _resolve(schema, settings, where, issues)
    if issues:
        raise ConfigError(issues)
    assert isinstance(out, dict)
    return out


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _resolve(node: Node, value: Any, path: str, issues: list[str]) -> Any:
    if isinstance(node, Record):
        return _record(node, value, path, issues)
    if isinstance(node, MapOf):
        if not isinstance(value, Mapping):
            issues.append(f"{path}: expected a mapping, found {value!r}")
            return {}
        if len(value) < node.min_items:
            issues.append(f"{path}: expected at least {node.min_items} entries, found {len(value)}")
        return {k: _resolve(node.value, v, _join(path, str(k)), issues) for k, v in value.items()}
    if isinstance(node, ListOf):
        if not isinstance(value, list | tuple):
            issues.append(f"{path}: expected a list, found {value!r}")
            return []
        if len(value) < node.min_items or (
            node.max_items is not None and len(value) > node.max_items
        ):
            issues.append(
                f"{path}: expected {node.min_items}..{node.max_items or 'any'} items, "
                f"found {len(value)}"
            )
        return [_resolve(node.item, v, _join(path, i), issues) for i, v in enumerate(value)]
    if isinstance(node, AnyOf):
        messages: list[str] = []
        for option in node.options:
            trial: list[str] = []
            out = _resolve(option, value, path, trial)
            if not trial:
                return out
            messages.extend(trial)
        issues.append(messages[0] if len(messages) == 1 else f"{path}: no form matches {value!r}")
        return value
    return _scalar(node, value, path, issues)


def _record(node: Record, value: Any, path: str, issues: list[str]) -> dict[str, Any]:
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        issues.append(f"{path}: expected a mapping, found {value!r}")
        return {}
    out: dict[str, Any] = {}
    for key in value:
        if key not in node.fields:
            issues.append(
                f"{_join(path, str(key))}: unknown key; expected one of {sorted(node.fields)}"
            )
    for key, sub in node.fields.items():
        if key in value:
            out[key] = _resolve(sub, value[key], _join(path, key), issues)
        elif key in node.required:
            issues.append(f"{_join(path, key)}: required key is missing")
        elif isinstance(sub, Record):
            out[key] = _record(sub, {}, _join(path, key), issues)
        elif isinstance(sub, Scalar) and sub.default is not None:
            out[key] = sub.default
        # Keys without a default stay absent, so "not given" differs from a value.
    return out


def _scalar(node: Scalar, value: Any, path: str, issues: list[str]) -> Any:
    kind = node.kind
    ok = {
        "int": isinstance(value, int) and not isinstance(value, bool),
        "float": isinstance(value, int | float) and not isinstance(value, bool),
        "bool": isinstance(value, bool),
        "str": isinstance(value, str),
        "any": True,
    }.get(kind, True)
    if not ok:
        issues.append(f"{path}: expected {kind}, found {value!r}")
        return value
    if kind == "float":
        value = float(value)
    if node.choices is not None and value not in node.choices:
        issues.append(f"{path}: expected one of {list(node.choices)}, found {value!r}")
    if kind in ("int", "float"):
        if node.minimum is not None and value < node.minimum:
            issues.append(f"{path}: expected >= {node.minimum}, found {value!r}")
        if node.maximum is not None and value > node.maximum:
            issues.append(f"{path}: expected <= {node.maximum}, found {value!r}")
    return value
