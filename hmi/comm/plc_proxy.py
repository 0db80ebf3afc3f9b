"""A :class:`~hmi.plc_view.PlcView` in a communication process, backed by the PLC process.

Snapshots come from shared memory (:class:`runtime.snapshot_channel.SnapshotReader`),
written by the PLC's cycle thread; status, variable info, commands, writes and forces
(a :class:`~hmi.plc_view.ForceControl`) are requests over a pipe to a small thread in
the PLC process that calls the real ``Plc`` (whose checks raise the same exceptions
here). Any server written against ``PlcView`` runs on this proxy unchanged.
"""

from __future__ import annotations

import itertools
import threading
import time
from multiprocessing.connection import Connection
from typing import Any

from hmi.comm.protocol import (
    Op,
    answer_id,
    decode_answer,
    encode_request,
    force_request,
    online_change_request,
    release_request,
)
from hmi.plc_view import Snapshot
from runtime.errors import PlcError
from runtime.snapshot_channel import SnapshotReader

REQUEST_TIMEOUT_S = 5.0
"""A request the PLC process has not answered within this time fails (PlcError)."""
ONLINE_CHANGE_TIMEOUT_S = 120.0
"""An online change loads and compiles a project before it ends: its own bound (s)."""
ONLINE_CHANGE_POLL_S = 0.1
"""How often the outcome of an online change is asked for (s)."""

STATUS_MAX_AGE_S = 0.05
"""Status answers are shared by callers for this long (one request per stream tick)."""

_EMPTY: Snapshot = (0.0, 0, {})


class PlcViewProxy:
    """``PlcView`` over a snapshot block and a request pipe; thread-safe.

    Parameters
    ----------
    reader
        The snapshot block the PLC's cycle thread writes.
    connection
        This process's end of the request pipe.
    timeout_s
        Longest wait for an answer (s).
    status_max_age_s
        How long one ``status()`` answer is reused (s).
    """

    def __init__(self, reader: SnapshotReader, connection: Connection,
                 timeout_s: float = REQUEST_TIMEOUT_S,
                 status_max_age_s: float = STATUS_MAX_AGE_S) -> None:
        self._reader = reader
        self._conn = connection
        self._timeout_s = timeout_s
        self._status_max_age_s = status_max_age_s
        self._lock = threading.Lock()
        self._ids = itertools.count(1)
        self._status: dict[str, Any] | None = None
        self._status_at = -1e9
        self._info: dict[str, dict[str, Any]] | None = None
        self._program = 0
        """Online changes seen in the status: a new one makes the variable info stale."""

    def status(self) -> dict[str, Any]:
        """The PLC's status (at most ``status_max_age_s`` old)."""
        now = time.monotonic()
        status = self._status
        if status is not None and now - self._status_at < self._status_max_age_s:
            return status
        result = self._request(Op.STATUS)
        if not isinstance(result, dict):
            raise PlcError(f"status answer is not a mapping: {type(result).__name__}")
        self._status, self._status_at = result, time.monotonic()
        program = result.get("online_change", {}).get("count", 0)
        if program != self._program:
            self._program, self._info = program, None
        return result

    def snapshot(self) -> Snapshot:
        """The latest snapshot the cycle thread published (empty before the first)."""
        snapshot = self._reader.read()
        return _EMPTY if snapshot is None else snapshot

    def variable_info(self) -> dict[str, dict[str, Any]]:
        """Static variable description, asked again only after an online change."""
        info = self._info
        if info is None:
            result = self._request(Op.VARIABLE_INFO)
            if not isinstance(result, dict):
                raise PlcError(f"variable info is not a mapping: {type(result).__name__}")
            info = self._info = result
        return info

    def command(self, name: str) -> None:
        """Queue a lifecycle command in the PLC; raises what ``Plc.command`` raises."""
        self._request(Op.COMMAND, name)
        self._status = None  # the next status shows its effect as soon as the PLC does

    def write_variable(self, name: str, value: Any) -> None:
        """Check and queue a write in the PLC; raises what ``Plc.write_variable`` raises."""
        self._request(Op.WRITE, name, value)

    def force_list(self) -> list[dict[str, Any]]:
        """The PLC's active forces."""
        result = self._request(Op.FORCES)
        if not isinstance(result, list):
            raise PlcError(f"forces answer is not a list: {type(result).__name__}")
        return result

    def force(self, name: str, value: Any, by: str) -> dict[str, Any]:
        """Force a variable in the PLC; raises what ``Plc.force`` raises."""
        result = self._request(Op.FORCE, name, force_request(value, by))
        self._status = None
        return dict(result)

    def release_force(self, name: str, by: str) -> None:
        """Release a forced variable in the PLC; raises what ``Plc.release_force`` raises."""
        self._request(Op.RELEASE, name, release_request(by))
        self._status = None

    def release_all_forces(self, by: str) -> list[str]:
        """Release every forced variable in the PLC; returns their names."""
        result = self._request(Op.RELEASE_ALL, None, release_request(by))
        self._status = None
        return list(result)

    def online_change(self, config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
        """Ask the PLC for an online change; raises what ``Plc.online_change`` raises."""
        ticket = self._request(Op.ONLINE_CHANGE, None,
                               online_change_request(config, dry_run, by))
        # Asked for its outcome between other requests: the pipe is never held for the
        # seconds a change takes to load and compile.
        deadline = time.monotonic() + ONLINE_CHANGE_TIMEOUT_S
        while True:
            answer = self._request(Op.ONLINE_CHANGE_RESULT, None, {"ticket": ticket})
            if answer.get("done"):
                self._status, self._info = None, None
                return dict(answer["record"])
            if time.monotonic() > deadline:
                raise PlcError(f"the online change did not end within "
                               f"{ONLINE_CHANGE_TIMEOUT_S:g} s")
            time.sleep(ONLINE_CHANGE_POLL_S)

    def close(self) -> None:
        """Release the snapshot block and the pipe (idempotent)."""
        self._reader.close()
        self._conn.close()

    def _request(self, op: Op, name: str | None = None, value: Any = None) -> Any:
        timeout_s = self._timeout_s
        with self._lock:
            request_id = next(self._ids)
            try:
                request = encode_request(request_id, op, name, value)
            except (ValueError, TypeError) as err:  # NaN or a foreign type: a bad value
                if "not JSON compliant" in str(err):
                    raise ValueError("expected a finite number, found NaN or an "
                                     "infinity") from err
                raise ValueError(f"cannot pass {value!r} to the PLC: {err}") from err
            try:
                self._conn.send_bytes(request)
                deadline = time.monotonic() + timeout_s
                while True:
                    left = deadline - time.monotonic()
                    if left <= 0 or not self._conn.poll(left):
                        raise PlcError(f"the PLC process did not answer {op.value} within "
                                       f"{timeout_s:g} s")
                    raw = self._conn.recv_bytes()
                    if answer_id(raw) == request_id:
                        break
                    # An answer to a request that already timed out: skip it.
            except (EOFError, OSError) as err:
                raise PlcError(f"the PLC process has gone: {err}") from err
        return decode_answer(raw)[1]
