"""``plc online-change CONFIG``: ask a running ``plc run`` to switch to its changed project.

The command talks to the PLC's HMI (``--url``, default http://127.0.0.1:8080/) with the
HMI's bearer token (``--token``, else ``$PLC_HMI_TOKEN``): ``POST /api/online-change``
with the project file's absolute name (the PLC reads it: the same machine's file).
It prints the change set and how the switch went. Exit 0 applied (or a dry run, or
nothing to change), 2 refused (needs a restart), invalid project or refused request,
1 no PLC answers or the switch did not happen.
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
from pathlib import Path
from typing import Any

from hmi.web.auth import TOKEN_ENV
from tools.commands.console import EXIT_CONFIG, EXIT_FAIL, EXIT_OK

DEFAULT_URL = "http://127.0.0.1:8080/"
TIMEOUT_S = 150.0
"""Longer than the HMI's own bound on an online change (loading, compiling, switch)."""
MAX_USER_CHARS = 64


@dataclass(frozen=True)
class OnlineChangeOptions:
    """The parsed command line of ``plc online-change``."""

    config: str
    dry_run: bool = False
    url: str | None = None
    token: str | None = None


_EXIT = {"applied": EXIT_OK, "dry_run": EXIT_OK, "unchanged": EXIT_OK,
         "refused": EXIT_CONFIG, "invalid": EXIT_CONFIG, "failed": EXIT_FAIL}


class _Refused(Exception):
    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


def online_change_command(options: OnlineChangeOptions) -> int:
    """Run ``plc online-change``; prints the outcome, returns the exit code."""
    try:
        record = _post(options)
    except _Refused as err:
        print(f"plc online-change: {err}", file=sys.stderr)
        return err.code
    outcome = str(record.get("outcome"))
    for line in describe(record):
        print(line, file=sys.stdout if _EXIT.get(outcome, EXIT_FAIL) == EXIT_OK
              else sys.stderr)
    return _EXIT.get(outcome, EXIT_FAIL)


def who() -> str:
    """``user@host plc online-change``, for the audit."""
    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        user = "unknown"
    text = "".join(c for c in f"{user}@{socket.gethostname()} plc online-change"
                   if c.isprintable())
    return text[:MAX_USER_CHARS] or "plc online-change"


def _post(options: OnlineChangeOptions) -> dict[str, Any]:
    url = options.url or DEFAULT_URL
    parsed = urllib.parse.urlsplit(url)
    if parsed.scheme not in ("http", "https") or not parsed.netloc:
        raise _Refused(f"expected --url http://HOST:PORT/, found {url!r}", EXIT_CONFIG)
    token = options.token or os.environ.get(TOKEN_ENV)
    if not token:
        raise _Refused(f"the HMI needs its token: give --token TOKEN or ${TOKEN_ENV} "
                       f"(plc run prints it)", EXIT_CONFIG)
    base = url if url.endswith("/") else url + "/"
    body = {"config": str(Path(options.config).resolve()), "dry_run": options.dry_run,
            "user": who()}
    request = urllib.request.Request(base + "api/online-change",
                                     data=json.dumps(body).encode(), method="POST")
    request.add_header("Content-Type", "application/json")
    request.add_header("Accept", "application/json")
    request.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(request, timeout=TIMEOUT_S) as response:
            return dict(json.loads(response.read().decode()))
    except urllib.error.HTTPError as err:
        with err:
            payload = _json_of(err)
        if isinstance(payload, dict) and "outcome" in payload:
            return payload  # refused, invalid, failed: the record says why
        message = (payload.get("error") if isinstance(payload, dict) else None) or (
            f"HTTP {err.code} {err.reason}")
        raise _Refused(str(message), EXIT_FAIL if err.code >= 500 else EXIT_CONFIG
                       ) from None
    except (urllib.error.URLError, OSError, ValueError) as err:
        reason = getattr(err, "reason", err)
        raise _Refused(f"no PLC answers at {base} ({reason}): is plc run serving its HMI "
                       f"there (--url)?", EXIT_FAIL) from None


def _json_of(err: urllib.error.HTTPError) -> Any:
    try:
        return json.loads(err.read().decode())
    except (ValueError, OSError):
        return None


def describe(record: dict[str, Any]) -> list[str]:
    """The lines ``plc online-change`` prints for a change record."""
    outcome = str(record.get("outcome"))
    lines: list[str] = []
    if outcome == "applied":
        sw = record.get("switch", {})
        lines.append(f"online change applied at PLC time {sw.get('time_s', 0):.3f} s, "
                     f"cycle {sw.get('cycle')} (switch {sw.get('switch_ms', 0):.3f} ms)")
    elif outcome == "dry_run":
        lines.append("dry run: nothing changed; the change would be:")
    elif outcome == "unchanged":
        lines.append("nothing to change: the project is the running one")
    else:
        lines.append(f"online change {outcome}; the PLC is untouched:")
        lines.extend(f"  {e}" for e in record.get("errors", []))
    lines.extend(_change_lines(record))
    return lines


def _change_lines(record: dict[str, Any]) -> list[str]:
    change = record.get("change")
    if not change:
        return []
    b, v = change["blocks"], change["variables"]
    out = [f"  blocks {key.replace('_', ' ')}: {', '.join(b[key])}"
           for key in ("added", "removed", "code_changed", "wiring_changed") if b[key]]
    for block, params in b["params_changed"].items():
        out.extend(f"  parameter {block}.{p}: {_shown(d['from'])} -> {_shown(d['to'])}"
                   for p, d in params.items())
    out += [f"  variables {key}: {', '.join(v[key])}" for key in ("added", "removed")
            if v[key]]
    out += [f"  variable {n} retyped: {d['from']} -> {d['to']}" for n, d in v["retyped"].items()]
    for task, lists in change["tasks"].items():
        out.append(f"  task {task}: {', '.join(lists['before'])} -> {', '.join(lists['after'])}")
    for block, state in record.get("state", {}).items():
        kept = f"  state of {block}: {len(state['copied'])} variable(s) carried over"
        if state["initialised"]:
            kept += "; initialised: " + ", ".join(f"{n} ({why})" for n, why in
                                                  state["initialised"].items())
        out.append(kept)
    return out


def _shown(value: Any) -> str:
    return json.dumps(value) if not isinstance(value, str) else repr(value)
