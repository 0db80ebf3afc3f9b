"""``plc check-cycle``: real-time compliance of each task against its YAML budgets."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    c = sub.add_parser("check-cycle", help="real-time compliance against the YAML budgets")
    add_project_arguments(c)
    c.add_argument("--cycles", type=int, default=1000,
                   help="counted cycles of the fastest task (default 1000)")
    c.add_argument("--warmup", type=int, default=0, metavar="N",
                   help="run N more cycles first and leave them out of every figure")
    c.add_argument("--repeat", type=int, default=1, metavar="K",
                   help="repeat the run K times; verdict on the worst run, spread reported")
    c.add_argument("--report", metavar="FILE.json", help="write the JSON report")
    c.add_argument("--junit", metavar="FILE.xml",
                   help="write JUnit XML: one test case per task and budget")
    c.add_argument("--plot", metavar="FILE.png",
                   help="draw each task's exec-time and lateness histograms with budgets")
    c.add_argument("--load", dest="loads", action="append", default=[],
                   metavar="cpu:N|io|hmi",
                   help="run beside a load: N busy processes, disk writes, or the HMI in "
                   "headless Chromium (repeatable)")
    c.add_argument("--quiet", action="store_true", help="no progress lines")
    c.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.compliance.check_cycle import CheckCycleOptions, check_cycle

    return check_cycle(CheckCycleOptions(
        config=args.config, overrides=args.overrides, cycles=args.cycles,
        warmup=args.warmup, repeat=args.repeat, report=args.report, junit=args.junit,
        plot=args.plot, quiet=args.quiet, loads=args.loads))
