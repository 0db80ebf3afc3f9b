"""``plc check-determinism``: two virtual-clock runs with the same seed must agree."""

from __future__ import annotations

import argparse
import sys

from tools.cli.project_argument import add_project_arguments
from tools.commands.console import EXIT_CONFIG


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    d = sub.add_parser("check-determinism",
                       help="run twice on the virtual clock; exit 1 if reports or traces differ")
    add_project_arguments(d)
    d.add_argument("--cycles", type=int, default=200, help="cycles of the fastest task per run")
    d.add_argument("--scenario", help="simulation scenario (default: the project's)")
    d.add_argument("--runs", type=int, default=2, help="number of runs compared (>= 2)")
    d.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.compliance.determinism import check_determinism_command

    if args.runs < 2 or args.cycles < 1:
        print("plc: check-determinism needs --runs >= 2 and --cycles >= 1", file=sys.stderr)
        return EXIT_CONFIG
    return check_determinism_command(args.config, args.overrides, args.cycles, args.scenario,
                                     args.runs)
