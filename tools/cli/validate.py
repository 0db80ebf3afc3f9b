"""``plc validate``: check a project; exit 2 with FILE:LINE:COL errors."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments
from tools.commands.console import EXIT_OK


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    v = sub.add_parser("validate", help="check a project; exit 2 with FILE:LINE:COL errors")
    add_project_arguments(v)
    v.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.run.project_loading import check_startable, load

    project = load(args.config, args.overrides)
    check_startable(project)
    n_vars, n_blocks = len(project.variables), len(project.blocks)
    print(f"{args.config}: valid ({len(project.tasks)} task(s), {len(project.devices)} "
          f"device(s), {n_blocks} block(s), {n_vars} variable(s))")
    return EXIT_OK
