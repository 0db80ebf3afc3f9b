"""``plc estimate``: the pose estimator offline on a recording."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    e = sub.add_parser("estimate", help="run the pose estimator offline on a recording")
    add_project_arguments(e)
    e.add_argument("--input", required=True, metavar="READINGS.csv")
    e.add_argument("--output", required=True, metavar="POSES.csv")
    e.add_argument("--block", help="estimator block of the project (default: the first)")
    e.add_argument("--calibration", metavar="CAL.yaml",
                   help="apply this Hall calibration (plc calibrate) to the readings")
    e.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.estimate import estimate_command

    return int(estimate_command(args.config, args.overrides, args.input, args.output,
                                args.block, args.calibration))
