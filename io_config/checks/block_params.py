"""A block's parameters: ``params`` and ``params_file`` against its declared param ports."""

from __future__ import annotations

from typing import Any

from io_config.checks.context import CheckContext
from io_config.params_file import ParamsFile, expectation, file_issue, read_params_file
from runtime.function_block import FunctionBlock
from runtime.schema_walk import KeyPath
from runtime.value_check import finite_problem


def check_params(ctx: CheckContext, cls: type[FunctionBlock], spec: dict[str, Any],
                 path: KeyPath) -> dict[str, Any]:
    """The block's checked parameters; unknown, invalid and missing ones are reported.

    Parameters
    ----------
    ctx
        The shared check state.
    cls
        The block type.
    spec
        The block's entry after the schema pass.
    path
        The block.
    """
    declared = cls.ports_of("param")
    loaded = ParamsFile()
    files = spec.get("params_file")
    # One file or a list (a baseline and a calibration): later files win.
    for i, file in enumerate([files] if isinstance(files, str) else files or []):
        where: KeyPath = ((*path, "params_file") if isinstance(files, str)
                          else (*path, "params_file", i))
        one = read_params_file(file, where, ctx.diag)
        loaded.values.update(one.values)
        loaded.marks.update(one.marks)
    given = spec.get("params", {})
    out: dict[str, Any] = {}
    for key, value in {**loaded.values, **given}.items():
        source = loaded if key not in given else None  # a file's text is never quoted
        if key not in declared:
            _param_issue(ctx, path, key, source,
                         f"unknown parameter of {cls.__name__}; expected one of: "
                         f"{', '.join(sorted(declared)) or '(none)'}")
            continue
        try:
            checked = declared[key].check(value)
        except (ValueError, TypeError) as err:
            _param_issue(ctx, path, key, source, str(err) if source is None
                         else expectation(declared[key], value))
            continue
        problem = finite_problem(checked, declared[key].iec_type)
        if problem is not None:
            _param_issue(ctx, path, key, source, problem)
            continue
        out[key] = checked
    for key, port in declared.items():
        if port.required and key not in out:
            ctx.diag.add((*path, "params"), f"missing required parameter {key!r}")
    return out


def _param_issue(ctx: CheckContext, path: KeyPath, key: str, source: ParamsFile | None,
                 message: str) -> None:
    """A parameter problem at the project's ``params.KEY``, or at the key's place in
    the ``params_file`` it came from (``source``)."""
    if source is None:
        ctx.diag.add((*path, "params", key), message)
    else:
        file_issue(source, key, (*path, "params_file"), message, ctx.diag)
