"""``plc bench``: timing benchmarks, each beside its baseline."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tools.commands.console import EXIT_OK


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    b = sub.add_parser("bench", help="timing benchmarks (medians and p99)")
    b.add_argument("--json", metavar="FILE", help="write the results as JSON")
    b.add_argument("--quick", action="store_true", help="fewer repetitions")
    b.add_argument("--only", action="append", default=[], metavar="NAME",
                   help="run only these benchmark groups")
    b.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.bench.suite import run_bench

    results = run_bench(quick=args.quick, only=args.only)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {args.json}")
    return EXIT_OK
