"""``plc online-change``: switch a running PLC to its changed project."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    oc = sub.add_parser("online-change", help="load the changed project into a running PLC "
                                              "(through its HMI) and switch at a cycle "
                                              "boundary, keeping the blocks' state")
    oc.add_argument("config", metavar="CONFIG",
                    help="the project file (the running one, or a YAML file in its folder)")
    oc.add_argument("--dry-run", action="store_true",
                    help="only show the change set; change nothing")
    oc.add_argument("--url", metavar="URL",
                    help="the running PLC's HMI (default http://127.0.0.1:8080/)")
    oc.add_argument("--token", help="the HMI's write token (else $PLC_HMI_TOKEN)")
    oc.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.online_change import OnlineChangeOptions, online_change_command

    return online_change_command(OnlineChangeOptions(args.config, args.dry_run, args.url,
                                                     args.token))
