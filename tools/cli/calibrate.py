"""``plc calibrate``: self-calibration of the Hall array with the robot."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    ca = sub.add_parser("calibrate", help="self-calibration of the Hall array with the robot")
    add_project_arguments(ca)
    ca.add_argument("--output", required=True, metavar="CAL.yaml")
    ca.add_argument("--input", metavar="CAL.csv",
                    help="fit this recording offline (else run the pattern on the machine)")
    ca.add_argument("--plot", metavar="FILE.png", help="draw the fitted gains and residuals")
    ca.add_argument("--record", metavar="CAL.csv", help="live: also save the samples")
    ca.add_argument("--scale", choices=("fixed-moment", "mean-gain"), default="fixed-moment",
                    help="fix the moment to the configured Br (default) or the mean gain to 1")
    ca.add_argument("--scenario", help="simulated machine: the magnet (default resting)")
    ca.add_argument("--half-width", type=float, default=20.0, metavar="MM",
                    help="half side of the square pattern (default 20 mm)")
    ca.add_argument("--points", type=int, default=6, help="positions per side (default 6)")
    ca.add_argument("--dwell", type=float, default=0.8, metavar="S",
                    help="averaging time per position (default 0.8 s)")
    ca.add_argument("--quiet", action="store_true", help="no progress line")
    ca.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.calibrate import CalibrateOptions, calibrate_command

    return calibrate_command(CalibrateOptions(
        config=args.config, output=args.output, overrides=args.overrides, input=args.input,
        plot=args.plot, record=args.record, scale=args.scale, scenario=args.scenario,
        half_width_mm=args.half_width, points_per_side=args.points, dwell_s=args.dwell,
        quiet=args.quiet))
