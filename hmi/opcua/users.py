"""The OPC UA users file: names with salted scrypt hashes, never plain passwords.

Format (YAML)::

    users:
      operator: scrypt$16384$8$1$<salt, base64>$<hash, base64>

Create entries with ``plc opcua-user add USERS_FILE NAME``.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import os
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from runtime.errors import ConfigError

SCRYPT_N = 2**14
"""scrypt cost (CPU and memory: 128 * N * r bytes = 16 MiB per check)."""
SCRYPT_R = 8
SCRYPT_P = 1
SALT_BYTES = 16
HASH_BYTES = 32
_SCHEME = "scrypt"
_NAME = re.compile(r"^[A-Za-z0-9_.@-]{1,64}$")


def hash_password(password: str, salt: bytes | None = None) -> str:
    """A salted scrypt hash of ``password`` in the users file's text form."""
    salt = os.urandom(SALT_BYTES) if salt is None else salt
    digest = hashlib.scrypt(password.encode(), salt=salt, n=SCRYPT_N, r=SCRYPT_R, p=SCRYPT_P,
                            dklen=HASH_BYTES)
    return "$".join((_SCHEME, str(SCRYPT_N), str(SCRYPT_R), str(SCRYPT_P),
                     base64.b64encode(salt).decode(), base64.b64encode(digest).decode()))


def verify_password(password: str, stored: str) -> bool:
    """Whether ``password`` matches ``stored`` (constant-time comparison).

    Raises
    ------
    ValueError
        ``stored`` is not a hash made by :func:`hash_password`.
    """
    parts = stored.split("$")
    if len(parts) != 6 or parts[0] != _SCHEME:
        raise ValueError(f"expected {_SCHEME}$N$r$p$salt$hash, found {stored[:12]!r}...")
    n, r, p = (int(x) for x in parts[1:4])
    salt, want = base64.b64decode(parts[4]), base64.b64decode(parts[5])
    got = hashlib.scrypt(password.encode(), salt=salt, n=n, r=r, p=p, dklen=len(want),
                         maxmem=256 * n * r + 1024 * 1024)
    return hmac.compare_digest(got, want)


@dataclass(frozen=True)
class UserBook:
    """The users allowed to write and command, by name -> stored hash."""

    hashes: dict[str, str]

    def check(self, name: str | None, password: str | None) -> bool:
        """Whether ``name`` is known and ``password`` is its password."""
        if name is None or password is None or name not in self.hashes:
            return False
        return verify_password(password, self.hashes[name])

    @classmethod
    def load(cls, path: Path) -> UserBook:
        """Read a users file.

        Raises
        ------
        runtime.errors.ConfigError
            Unreadable, not YAML of the documented form, or a malformed hash.
        """
        try:
            data = yaml.safe_load(path.read_text()) if path.exists() else None
        except (OSError, yaml.YAMLError) as err:
            raise ConfigError([f"{path}:1:1: users: cannot read the users file: {err}"]) from err
        if data is None:
            raise ConfigError([f"{path}:1:1: users: no such users file (create it with "
                               f"plc opcua-user add {path} NAME)"])
        users = data.get("users") if isinstance(data, dict) else None
        if not isinstance(users, dict):
            raise ConfigError([f"{path}:1:1: users: expected a mapping 'users: {{NAME: HASH}}'"])
        issues = []
        for name, stored in users.items():
            if not isinstance(stored, str) or not stored.startswith(_SCHEME + "$"):
                issues.append(f"{path}:1:1: users.{name}: expected a hash made by "
                              "plc opcua-user add, found something else (plain password?)")
        if issues:
            raise ConfigError(issues)
        return cls({str(k): str(v) for k, v in users.items()})


def add_user(path: Path, name: str, password: str) -> bool:
    """Add or replace ``name`` in the users file (created when absent, mode 0600).

    Returns
    -------
    bool
        True when the name was new, False when its password was replaced.

    Raises
    ------
    ValueError
        The name has other characters than letters, digits and ``_.@-``, or the
        password is empty.
    runtime.errors.ConfigError
        The existing file is not a users file.
    """
    if not _NAME.match(name):
        raise ValueError(f"expected a user name of letters, digits and _.@- (1..64), "
                         f"found {name!r}")
    if not password:
        raise ValueError("expected a non-empty password")
    hashes = dict(UserBook.load(path).hashes) if path.exists() else {}
    new = name not in hashes
    hashes[name] = hash_password(password)
    text = ("# OPC UA users of capsule-plc: salted scrypt hashes (plc opcua-user add)\n"
            + yaml.safe_dump({"users": hashes}, sort_keys=True))
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return new
