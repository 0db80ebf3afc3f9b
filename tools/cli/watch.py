"""``plc watch``: print each change of variables of a running PLC (through its HMI)."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    wa = sub.add_parser("watch", help="print each change of variables of a running PLC: "
                                      "value, quality, forced (through its HMI)")
    wa.add_argument("names", nargs="+", metavar="NAME", help="process-image variable")
    wa.add_argument("--url", metavar="URL",
                    help="the running PLC's HMI (default http://127.0.0.1:8080/)")
    wa.add_argument("--rate", type=float, metavar="HZ",
                    help="lines per second per variable, at most (default 2)")
    wa.add_argument("--duration", type=float, metavar="S",
                    help="stop after S seconds (default: at Ctrl-C)")
    wa.add_argument("--token", help="the HMI's token (else $PLC_HMI_TOKEN; reading needs "
                                    "none)")
    wa.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.watch import WatchCommandError, options_from, watch_command

    try:
        options = options_from(args.names, args.url, args.rate, args.duration, args.token)
    except WatchCommandError as err:
        print(str(err), file=sys.stderr)
        return err.code
    return watch_command(options)
