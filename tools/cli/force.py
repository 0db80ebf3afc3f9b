"""``plc force``: force, release or list forced variables of a running PLC."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    fo = sub.add_parser("force", help="force, release or list forced variables of a "
                                      "running PLC (through its HMI)")
    fo.add_argument("name", nargs="?", metavar="NAME", help="process-image variable")
    fo.add_argument("value", nargs="?", metavar="VALUE",
                    help="1.5, 42, true, [1, 2, 3] or text (checked as a write)")
    fo.add_argument("--release", metavar="NAME", help="release one forced variable")
    fo.add_argument("--release-all", action="store_true", help="release every force")
    fo.add_argument("--list", action="store_true", help="list the active forces")
    fo.add_argument("--url", metavar="URL",
                    help="the running PLC's HMI (default http://127.0.0.1:8080/)")
    fo.add_argument("--token", help="the HMI's write token (else $PLC_HMI_TOKEN)")
    fo.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.force import ForceCommandError, force_command, options_from

    try:
        options = options_from(args.name, args.value, args.release, args.release_all,
                               args.list, args.url, args.token)
    except ForceCommandError as err:
        print(str(err), file=sys.stderr)
        return err.code
    return force_command(options)
