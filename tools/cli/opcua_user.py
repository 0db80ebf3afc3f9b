"""``plc opcua-user add``: the OPC UA users file (hashed passwords)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    ou = sub.add_parser("opcua-user", help="manage the OPC UA users file (hashed passwords)")
    ousub = ou.add_subparsers(dest="action", required=True, metavar="ACTION")
    oa = ousub.add_parser("add", help="add a user or change a password")
    oa.add_argument("users_file", metavar="USERS_FILE")
    oa.add_argument("name", metavar="NAME")
    oa.add_argument("--password-stdin", action="store_true",
                    help="read the password from the first line of standard input")
    ou.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.opcua_user import opcua_user_add

    return opcua_user_add(args.users_file, args.name, args.password_stdin)
