"""``plc baseline``: capture the Hall baseline without the magnet."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    bl = sub.add_parser("baseline", help="capture the Hall baseline without the magnet")
    add_project_arguments(bl)
    bl.add_argument("--output", required=True, metavar="FILE.yaml")
    bl.add_argument("--samples", type=int, default=100)
    bl.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.baseline import capture_baseline

    return int(capture_baseline(args.config, args.overrides, args.output, args.samples))
