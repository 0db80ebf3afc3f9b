"""The HMI's HTTP API: status, variables, layout, commands and writes.

Every answer is JSON. Every POST needs ``Authorization: Bearer TOKEN`` (401 without,
403 when wrong). Bad input gets a 400 with ``{"error": "..."}`` saying what arrived,
never a traceback.

Routes:

``GET /api/status``
    ``PlcView.status()``.
``GET /api/variables[?filter=TEXT]``
    name -> ``{value, quality, quality_name, timestamp_s, type, shape, area, unit,
    writable, min, max}``; ``filter`` is a case-insensitive substring, or a glob when it
    holds ``*`` or ``?``; at most :data:`MAX_FILTER_CHARS` characters (else 400).
``GET /api/variables/NAME``
    One such entry (404 if unknown).
``GET /api/layout``
    The layout with its defaults, plus ``missing``: the names the PLC lacks.
``POST /api/command``
    ``{"command": "start"|"stop"|"quick_stop"|"ack"}``: 200, 400 unknown command,
    409 not allowed in the current state.
``POST /api/variables/NAME``
    ``{"value": V}``: 200, 400 bad value, 403 not writable, 404 unknown name.
``GET /api/forces``
    ``{"count": N, "forces": [{name, value, area, point, by, since}]}``.
``POST /api/forces``
    ``{"name": NAME, "value": V[, "user": WHO]}``: force any process-image variable;
    200 ``{"ok": true, "force": {...}}``, 400 bad value, 403 a drive's command without
    ``force: allowed``, 404 unknown name. Audited as ``hmi ADDRESS (WHO)``.
``POST /api/forces/release``
    ``{"name": NAME[, "user": WHO]}`` or ``{"all": true[, "user": WHO]}``: 200
    ``{"ok": true, "released": [names]}``, 404 unknown name, 409 not forced.
``POST /api/online-change``
    ``{["config": FILE,] ["dry_run": true,] ["user": WHO]}``: load the changed project
    (default: the running project's file; else a YAML file in its folder), answer its
    change set and, unless a dry run, switch to it at a cycle boundary. The body is the
    change record (``outcome``, ``errors``, ``change``, ``state``, ``switch``, ``files``)
    with 200 applied, dry run or unchanged; 409 refused (needs a restart) or another
    change in progress; 400 invalid project or file; 503 the switch did not happen.
    Audited as ``hmi ADDRESS (WHO)``.
"""

from __future__ import annotations

import asyncio
import fnmatch
import functools
import json
import logging
import re
from collections.abc import Awaitable, Callable
from typing import Any

from aiohttp import web

from hmi.plc_view import (
    OPERATOR_COMMANDS,
    ForceControl,
    OnlineChangeControl,
    PlcCommand,
    PlcView,
)
from hmi.web.auth import AuthResult, check_bearer
from hmi.web.json_codec import to_json
from hmi.web.layout import HmiLayout
from runtime.errors import BindingError, PlcError, StateError

_log = logging.getLogger(__name__)

QUALITY_NAMES = ("GOOD", "STALE", "BAD")
"""Quality number (0/1/2) -> name, as in ``runtime.process_image.Quality``."""

_SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})

Handler = Callable[[web.Request], Awaitable[web.StreamResponse]]


def json_response(payload: Any, status: int = 200) -> web.Response:
    """A JSON answer encoded by :func:`hmi.web.json_codec.to_json` (NaN becomes null)."""
    return web.Response(
        text=to_json(payload),
        status=status,
        content_type="application/json",
        headers={"Cache-Control": "no-store"},
    )


def error_response(status: int, message: str) -> web.Response:
    """``{"error": message}`` with the given HTTP status."""
    return json_response({"error": message}, status=status)


def quality_name(quality: int) -> str:
    """``"GOOD"``, ``"STALE"`` or ``"BAD"``; anything unexpected counts as BAD."""
    index = int(quality)
    return QUALITY_NAMES[index] if 0 <= index < len(QUALITY_NAMES) else "BAD"


MAX_FILTER_CHARS = 200
"""Longest ``filter`` accepted (a variable name is far shorter)."""

MAX_USER_CHARS = 64
"""Longest ``user`` a force request may name itself with (for the audit)."""


@functools.lru_cache(maxsize=32)
def _glob(pattern: str) -> re.Pattern[str]:
    # Own small cache: fnmatch's keeps up to 32768 compiled patterns, which any client
    # could fill with distinct long filters (hundreds of MB, never released).
    return re.compile(fnmatch.translate(pattern))


def name_matches(name: str, pattern: str) -> bool:
    """Case-insensitive substring match, or glob match when ``pattern`` has ``*``/``?``."""
    if not pattern:
        return True
    if "*" in pattern or "?" in pattern:
        return _glob(pattern.lower()).match(name.lower()) is not None
    return pattern.lower() in name.lower()


def variable_entry(
    info: dict[str, Any] | None, sample: tuple[Any, int, float] | None
) -> dict[str, Any]:
    """Merge a variable's static info and its latest sample into one table row.

    A variable the snapshot does not hold (yet) shows ``value: null`` and BAD quality.
    """
    row: dict[str, Any] = {}
    if info is not None:
        row.update(
            type=info.get("type"),
            shape=info.get("shape", []),
            area=info.get("area"),
            unit=info.get("unit", ""),
            writable=bool(info.get("writable", False)),
            min=info.get("min"),
            max=info.get("max"),
        )
    if sample is None:
        row.update(value=None, quality=2, quality_name="BAD", timestamp_s=None)
    else:
        value, quality, timestamp_s = sample
        row.update(
            value=value,
            quality=int(quality),
            quality_name=quality_name(quality),
            timestamp_s=timestamp_s,
        )
    return row


async def _read_json_object(request: web.Request) -> dict[str, Any] | web.Response:
    """The request body as a JSON object, or a 400 answer saying what was wrong."""
    data = await request.read()
    try:
        raw = data.decode("utf-8")
    except UnicodeDecodeError as err:
        return error_response(400, f"body is not UTF-8: byte {err.start} is not valid")
    if not raw.strip():
        return error_response(400, "empty body: expected a JSON object")

    def refuse_constant(constant: str) -> Any:
        raise ValueError(f"{constant} is not a valid JSON number")

    try:
        body = json.loads(raw, parse_constant=refuse_constant)
    except RecursionError:
        return error_response(400, "body is nested too deeply")
    except ValueError as err:
        # JSONDecodeError is a ValueError too; so is an integer of over 4300 digits.
        return error_response(400, f"body is not valid JSON: {str(err)[:200]}")
    if not isinstance(body, dict):
        return error_response(400, f"expected a JSON object, found {type(body).__name__}")
    return body


class HmiApi:
    """Route handlers bound to one PLC, layout and token.

    Parameters
    ----------
    plc
        The PLC the answers come from and the commands go to.
    layout
        Which variables feed the page's views.
    token
        Bearer token every POST must carry.
    """

    def __init__(self, plc: PlcView, layout: HmiLayout, token: str) -> None:
        self._plc = plc
        self._layout = layout
        self._token = token

    def add_routes(self, app: web.Application) -> None:
        """Register the ``/api`` routes and the auth and error middlewares on ``app``."""
        app.middlewares.append(self._error_middleware)
        app.middlewares.append(self._auth_middleware)
        app.router.add_get("/api/status", self.get_status)
        app.router.add_get("/api/variables", self.get_variables)
        app.router.add_get("/api/variables/{name}", self.get_variable)
        app.router.add_get("/api/layout", self.get_layout)
        app.router.add_post("/api/command", self.post_command)
        app.router.add_post("/api/variables/{name}", self.post_variable)
        app.router.add_get("/api/forces", self.get_forces)
        app.router.add_post("/api/forces", self.post_force)
        app.router.add_post("/api/forces/release", self.post_release)
        app.router.add_post("/api/online-change", self.post_online_change)

    @web.middleware
    async def _error_middleware(self, request: web.Request, handler: Handler) -> web.StreamResponse:
        """Turn every failure under ``/api`` into a JSON error; never leak a traceback."""
        try:
            return await handler(request)
        except web.HTTPException as err:
            if not request.path.startswith("/api"):
                raise
            return error_response(err.status, err.reason)
        except Exception:
            _log.exception("HMI request %s %s failed", request.method, request.path)
            return error_response(500, "internal error in the HMI server (see the PLC log)")

    @web.middleware
    async def _auth_middleware(self, request: web.Request, handler: Handler) -> web.StreamResponse:
        """Require the bearer token on every state-changing request."""
        if request.method not in _SAFE_METHODS:
            result = check_bearer(request.headers.get("Authorization"), self._token)
            if result is AuthResult.MISSING:
                response = error_response(401, "missing token: send 'Authorization: Bearer TOKEN'")
                response.headers["WWW-Authenticate"] = 'Bearer realm="plc-hmi"'
                return response
            if result is AuthResult.WRONG:
                return error_response(403, "wrong token")
        return await handler(request)

    async def get_status(self, request: web.Request) -> web.Response:
        """``GET /api/status``."""
        return json_response(self._plc.status())

    async def get_variables(self, request: web.Request) -> web.Response:
        """``GET /api/variables[?filter=TEXT]``."""
        pattern = request.query.get("filter", "")
        if len(pattern) > MAX_FILTER_CHARS:
            return error_response(400, f"filter longer than {MAX_FILTER_CHARS} characters")
        info = self._plc.variable_info()
        _, _, values = self._plc.snapshot()
        names = [n for n in dict.fromkeys([*info, *values]) if name_matches(n, pattern)]
        return json_response({n: variable_entry(info.get(n), values.get(n)) for n in names})

    async def get_variable(self, request: web.Request) -> web.Response:
        """``GET /api/variables/NAME``."""
        name = request.match_info["name"]
        info = self._plc.variable_info()
        _, _, values = self._plc.snapshot()
        if name not in info and name not in values:
            return error_response(404, f"unknown variable {name!r}")
        return json_response({name: variable_entry(info.get(name), values.get(name))})

    async def get_layout(self, request: web.Request) -> web.Response:
        """``GET /api/layout``: the layout and the names the PLC does not have."""
        payload = self._layout.to_dict()
        payload["missing"] = self._layout.missing_names(self._plc.variable_info())
        return json_response(payload)

    async def post_command(self, request: web.Request) -> web.Response:
        """``POST /api/command`` with ``{"command": NAME}``."""
        body = await _read_json_object(request)
        if isinstance(body, web.Response):
            return body
        raw = body.get("command")
        allowed = ", ".join(c.value for c in PlcCommand if c in OPERATOR_COMMANDS)
        if not isinstance(raw, str):
            return error_response(400, f"expected 'command' to be one of {allowed}, found {raw!r}")
        try:
            command = PlcCommand(raw)
        except ValueError:
            command = None
        if command not in OPERATOR_COMMANDS:
            return error_response(400, f"unknown command {raw!r} (expected one of {allowed})")
        assert command is not None
        try:
            self._plc.command(command.value)
        except StateError as err:
            return error_response(409, f"{command.value} not allowed now: {err}")
        except ValueError as err:
            return error_response(400, str(err))
        except PlcError as err:
            return error_response(409, f"{command.value} refused: {err}")
        return json_response({"ok": True, "command": command.value})

    async def post_variable(self, request: web.Request) -> web.Response:
        """``POST /api/variables/NAME`` with ``{"value": V}``."""
        name = request.match_info["name"]
        body = await _read_json_object(request)
        if isinstance(body, web.Response):
            return body
        if "value" not in body or body["value"] is None:
            return error_response(
                400, "expected a JSON object with a 'value', e.g. {\"value\": 1.5}"
            )
        value = body["value"]
        if isinstance(value, dict):
            return error_response(
                400, "expected a number, boolean, string or list as 'value', found an object"
            )
        try:
            self._plc.write_variable(name, value)
        except BindingError as err:
            return error_response(404, f"unknown variable {name!r}: {err}")
        except KeyError:
            return error_response(404, f"unknown variable {name!r}")
        except PermissionError as err:
            return error_response(403, f"variable {name!r} is not writable: {err}")
        except (ValueError, TypeError, OverflowError, RecursionError) as err:
            return error_response(400, f"value refused for {name!r}: {str(err)[:300]}")
        except StateError as err:
            return error_response(409, f"write to {name!r} not allowed now: {err}")
        return json_response({"ok": True, "name": name, "value": value})

    # -- forces -------------------------------------------------------------------------

    def _forces(self) -> ForceControl | web.Response:
        plc = self._plc
        if not isinstance(plc, ForceControl):
            return error_response(501, "this PLC does not support forcing")
        return plc

    async def get_forces(self, request: web.Request) -> web.Response:
        """``GET /api/forces``."""
        plc = self._forces()
        if isinstance(plc, web.Response):
            return plc
        forces = plc.force_list()
        return json_response({"count": len(forces), "forces": forces})

    async def post_force(self, request: web.Request) -> web.Response:
        """``POST /api/forces`` with ``{"name": NAME, "value": V[, "user": WHO]}``."""
        plc = self._forces()
        if isinstance(plc, web.Response):
            return plc
        body = await _read_json_object(request)
        if isinstance(body, web.Response):
            return body
        name = body.get("name")
        if not isinstance(name, str) or not name:
            return error_response(400, "expected a JSON object with a 'name' and a 'value', "
                                       "e.g. {\"name\": \"sensors.ok\", \"value\": true}")
        value = body.get("value")
        if value is None or isinstance(value, dict):
            return error_response(400, f"expected a number, boolean, string or list as "
                                       f"'value' to force {name!r}")
        by = _who(request, body)
        if isinstance(by, web.Response):
            return by
        try:
            entry = plc.force(name, value, by)
        except BindingError as err:
            return error_response(404, f"unknown variable {name!r}: {err}")
        except PermissionError as err:
            return error_response(403, f"forcing {name!r} refused: {err}")
        except (ValueError, TypeError, OverflowError, RecursionError) as err:
            return error_response(400, f"value refused for {name!r}: {str(err)[:300]}")
        return json_response({"ok": True, "force": entry})

    async def post_release(self, request: web.Request) -> web.Response:
        """``POST /api/forces/release`` with ``{"name": NAME}`` or ``{"all": true}``."""
        plc = self._forces()
        if isinstance(plc, web.Response):
            return plc
        body = await _read_json_object(request)
        if isinstance(body, web.Response):
            return body
        by = _who(request, body)
        if isinstance(by, web.Response):
            return by
        name = body.get("name")
        if body.get("all") is True and name is None:
            return json_response({"ok": True, "released": plc.release_all_forces(by)})
        if not isinstance(name, str) or not name:
            return error_response(400, "expected {\"name\": NAME} or {\"all\": true}")
        try:
            plc.release_force(name, by)
        except BindingError as err:
            return error_response(404, f"unknown variable {name!r}: {err}")
        except KeyError as err:
            return error_response(409, str(err.args[0] if err.args else f"{name} is not "
                                                                          "forced"))
        return json_response({"ok": True, "released": [name]})


    # -- online change ------------------------------------------------------------------

    async def post_online_change(self, request: web.Request) -> web.Response:
        """``POST /api/online-change`` with ``{"config"?, "dry_run"?, "user"?}``."""
        plc = self._plc
        if not isinstance(plc, OnlineChangeControl):
            return error_response(501, "this PLC does not support online change")
        body = await _read_json_object(request)
        if isinstance(body, web.Response):
            return body
        config = body.get("config")
        if config is not None and (not isinstance(config, str) or not config
                                   or len(config) > MAX_CONFIG_CHARS):
            return error_response(400, f"expected 'config' to be a project file name of 1 "
                                       f"to {MAX_CONFIG_CHARS} characters")
        dry_run = body.get("dry_run", False)
        if not isinstance(dry_run, bool):
            return error_response(400, f"expected 'dry_run' to be true or false, found "
                                       f"{str(dry_run)[:40]!r}")
        by = _who(request, body)
        if isinstance(by, web.Response):
            return by
        loop = asyncio.get_running_loop()
        # Seconds of loading and compiling: not on the server's loop, which streams.
        try:
            record = await loop.run_in_executor(None, plc.online_change, config, dry_run, by)
        except ValueError as err:
            return error_response(400, str(err))
        except StateError as err:
            return error_response(409, f"online change not possible now: {err}")
        status = _ONLINE_CHANGE_STATUS.get(str(record.get("outcome")), 500)
        if status != 200:
            errors = record.get("errors") or [str(record.get("outcome"))]
            record = {**record, "error": f"online change {record.get('outcome')}: "
                                         f"{errors[0]}"}
        return json_response(record, status=status)


_ONLINE_CHANGE_STATUS = {"applied": 200, "dry_run": 200, "unchanged": 200, "refused": 409,
                         "invalid": 400, "failed": 503}
"""HTTP status of each online-change outcome."""

MAX_CONFIG_CHARS = 4096
"""Longest project file name an online-change request may give."""


def _who(request: web.Request, body: dict[str, Any]) -> str | web.Response:
    """``hmi ADDRESS`` or ``hmi ADDRESS (USER)`` for the audit, or a 400 answer."""
    who = f"hmi {request.remote or 'unknown'}"
    user = body.get("user")
    if user is None:
        return who
    if (not isinstance(user, str) or not 0 < len(user) <= MAX_USER_CHARS
            or not user.isprintable()):
        return error_response(400, f"expected 'user' to be 1 to {MAX_USER_CHARS} printable "
                                   f"characters, found {str(user)[:80]!r}")
    return f"{who} ({user})"
