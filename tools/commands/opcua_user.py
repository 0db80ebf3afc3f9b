"""``plc opcua-user add USERS_FILE NAME``: add a user allowed to write over OPC UA."""

from __future__ import annotations

import getpass
import sys
from pathlib import Path

from hmi.opcua.users import add_user


def opcua_user_add(users_file: str, name: str, password_stdin: bool = False) -> int:
    """Ask for a password (twice) or read it from stdin, store its salted hash.

    Returns the exit code: 0 when stored, 2 for a bad name, an empty password or two
    passwords that differ.
    """
    if password_stdin:
        password = sys.stdin.readline().rstrip("\n")
    else:
        password = getpass.getpass(f"password for {name}: ")
        if getpass.getpass("again: ") != password:
            print("plc: the two passwords differ; nothing stored", file=sys.stderr)
            return 2
    try:
        new = add_user(Path(users_file), name, password)
    except ValueError as err:
        print(f"plc: {err}", file=sys.stderr)
        return 2
    print(f"{users_file}: {'added' if new else 'changed the password of'} {name}")
    return 0
