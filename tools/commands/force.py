"""``plc force``: force, release and list forces of a running PLC through its HMI API.

The command talks to the HMI server of a ``plc run`` (``--url``, default
http://127.0.0.1:8080/) with the HMI's bearer token (``--token``, else
``$PLC_HMI_TOKEN``), as the page does. Every refusal is one line on stderr: exit 2
for what the PLC or the command line refused (unknown name, bad value, a drive's
command without ``force: allowed``, wrong token), exit 1 when no PLC answers.
"""

from __future__ import annotations

import getpass
import json
import os
import socket
import sys
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass
from enum import Enum
from typing import Any

from hmi.web.auth import TOKEN_ENV
from tools.commands.console import EXIT_CONFIG, EXIT_FAIL, EXIT_OK

DEFAULT_URL = "http://127.0.0.1:8080/"
TIMEOUT_S = 10.0
MAX_USER_CHARS = 64
"""As the HMI API accepts (``hmi.web.api.MAX_USER_CHARS``)."""


class ForceVerb(Enum):
    """What ``plc force`` was asked to do."""

    FORCE = "force"
    RELEASE = "release"
    RELEASE_ALL = "release_all"
    LIST = "list"


@dataclass(frozen=True)
class ForceOptions:
    """The parsed command line of ``plc force``.

    Attributes
    ----------
    verb
        Force, release one, release all or list.
    name
        The variable (force, release).
    value
        The value as typed (force): JSON (``1.5``, ``true``, ``[1, 2]``), ``TRUE`` /
        ``FALSE``, else the text as a STRING.
    url
        The HMI's address.
    token
        The HMI's bearer token (None: ``$PLC_HMI_TOKEN``).
    """

    verb: ForceVerb
    name: str | None
    value: str | None
    url: str
    token: str | None


class ForceCommandError(Exception):
    """A refusal of ``plc force``, with its exit code."""

    def __init__(self, message: str, code: int = EXIT_CONFIG) -> None:
        super().__init__(message)
        self.code = code


def options_from(name: str | None, value: str | None, release: str | None,
                 release_all: bool, list_forces: bool, url: str | None,
                 token: str | None) -> ForceOptions:
    """Check the combination of arguments.

    Raises
    ------
    ForceCommandError
        A combination that does not make one request (exit 2).
    """
    chosen = [v for v, on in ((ForceVerb.RELEASE, release is not None),
                              (ForceVerb.RELEASE_ALL, release_all),
                              (ForceVerb.LIST, list_forces)) if on]
    if len(chosen) > 1:
        raise ForceCommandError("plc force: give one of --release NAME, --release-all and "
                                "--list")
    url = url or DEFAULT_URL
    if chosen:
        if name is not None or value is not None:
            raise ForceCommandError(f"plc force: --{chosen[0].value.replace('_', '-')} takes "
                                    f"no NAME VALUE")
        return ForceOptions(chosen[0], release, None, url, token)
    if name is None or value is None:
        raise ForceCommandError("plc force: expected NAME VALUE (or --release NAME, "
                                "--release-all, --list)")
    return ForceOptions(ForceVerb.FORCE, name, value, url, token)


def parse_value(text: str) -> Any:
    """The value of ``plc force NAME VALUE``: JSON, TRUE/FALSE, else the text itself."""
    if text.upper() in ("TRUE", "FALSE"):
        return text.upper() == "TRUE"
    try:
        return json.loads(text, parse_constant=lambda c: text)
    except ValueError:
        return text


def who() -> str:
    """``user@host``, for the audit (at most :data:`MAX_USER_CHARS` characters)."""
    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        user = "unknown"
    text = f"{user}@{socket.gethostname()} plc force"
    text = "".join(c for c in text if c.isprintable())
    return text[:MAX_USER_CHARS] or "plc force"


def force_command(options: ForceOptions) -> int:
    """Run ``plc force``; prints the outcome, returns the exit code."""
    try:
        for line in _run(options):
            print(line)
    except ForceCommandError as err:
        print(str(err), file=sys.stderr)
        return err.code
    return EXIT_OK


def _run(options: ForceOptions) -> list[str]:
    api = _Api(options.url, options.token or os.environ.get(TOKEN_ENV) or None)
    if options.verb is ForceVerb.LIST:
        forces = api.call("GET", "api/forces")["forces"]
        if not forces:
            return ["no variables forced"]
        return [f"{f['name']} = {_shown(f['value'])} ({_AREA_WORDS.get(f['area'], f['area'])}"
                f", forced by {f['by']} since {f['since']})" for f in forces]
    user = who()
    if options.verb is ForceVerb.RELEASE_ALL:
        released = api.call("POST", "api/forces/release", {"all": True, "user": user},
                            )["released"]
        return [f"released {len(released)}: {', '.join(released)}" if released
                else "no variables were forced"]
    assert options.name is not None
    if options.verb is ForceVerb.RELEASE:
        api.call("POST", "api/forces/release", {"name": options.name, "user": user})
        return [f"released {options.name}"]
    assert options.value is not None
    entry = api.call("POST", "api/forces", {"name": options.name,
                                            "value": parse_value(options.value),
                                            "user": user})["force"]
    return [f"forced {entry['name']} = {_shown(entry['value'])} ({_area(entry['area'])})"]


def _shown(value: Any) -> str:
    return json.dumps(value) if not isinstance(value, str) else repr(value)


_AREA_WORDS = {"I": "input", "Q": "output", "M": "memory"}


def _area(area: str) -> str:
    return {"I": "input: the blocks read it from the next cycle",
            "Q": "output: the devices get it from the next cycle",
            "M": "memory: held after the latch and before the publish"}.get(area, area)


class _Api:
    """Requests to one HMI server."""

    def __init__(self, url: str, token: str | None) -> None:
        parsed = urllib.parse.urlsplit(url)
        if parsed.scheme not in ("http", "https") or not parsed.netloc:
            raise ForceCommandError(f"plc force: expected --url http://HOST:PORT/, found "
                                    f"{url!r}")
        self.base = url if url.endswith("/") else url + "/"
        self.token = token

    def call(self, method: str, path: str, body: dict[str, Any] | None = None) -> Any:
        """The decoded JSON answer.

        Raises
        ------
        ForceCommandError
            Refused (exit 2, the server's message), or no answer (exit 1).
        """
        if method == "POST" and not self.token:
            raise ForceCommandError(f"plc force: the HMI needs its token: give --token "
                                    f"TOKEN or ${TOKEN_ENV} (plc run prints it)")
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.base + path, data=data, method=method)
        request.add_header("Accept", "application/json")
        if data is not None:
            request.add_header("Content-Type", "application/json")
        if self.token:
            request.add_header("Authorization", f"Bearer {self.token}")
        try:
            with urllib.request.urlopen(request, timeout=TIMEOUT_S) as response:
                return json.loads(response.read().decode())
        except urllib.error.HTTPError as err:
            with err:
                message = _error_text(err)
            if err.code in (401, 403) and "token" in message:
                raise ForceCommandError(f"plc force: {message}: give the HMI's token with "
                                        f"--token or ${TOKEN_ENV}") from None
            code = EXIT_FAIL if err.code >= 500 else EXIT_CONFIG
            raise ForceCommandError(f"plc force: {message}", code) from None
        except (urllib.error.URLError, OSError, ValueError) as err:
            reason = getattr(err, "reason", err)
            raise ForceCommandError(f"plc force: no PLC answers at {self.base} ({reason}): "
                                    f"is plc run serving its HMI there (--url)?",
                                    EXIT_FAIL) from None


def _error_text(err: urllib.error.HTTPError) -> str:
    """The ``error`` of a JSON error answer, else the HTTP status."""
    try:
        payload = json.loads(err.read().decode())
        if isinstance(payload, dict) and isinstance(payload.get("error"), str):
            return str(payload["error"])
    except (ValueError, OSError):
        pass
    return f"HTTP {err.code} {err.reason}"
