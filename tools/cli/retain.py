"""``plc retain show|clear``: the retained values of a project."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    rt = sub.add_parser("retain", help="show or clear the retained values of a project")
    rsub = rt.add_subparsers(dest="action", required=True, metavar="ACTION")
    add_project_arguments(rsub.add_parser("show", help="both slots and the newest values"))
    add_project_arguments(rsub.add_parser(
        "clear", help="remove the retain file (initial values next run)"))
    rt.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.retain import retain_clear, retain_show

    if args.action == "show":
        return retain_show(args.config, args.overrides)
    return retain_clear(args.config, args.overrides)
