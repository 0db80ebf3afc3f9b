"""Communication servers (the HMI, later OPC UA, ...) in a process of their own.

In CPython every thread of a process shares one interpreter lock, so a web server in
the PLC's process delays the cycle whenever it runs Python. :class:`CommProcessHost`
starts the servers in a separate process instead; the PLC side keeps only:

- a snapshot sink on the cycle thread: one serialization and one copy into shared
  memory per published snapshot, whatever the number of clients
  (:mod:`runtime.snapshot_channel`);
- a request thread that answers ``status``, ``variable_info``, ``command``,
  ``write``, the force requests and ``online_change`` by calling the real PLC, whose
  checks decide and whose queues apply them at the next cycle boundary
  (:mod:`hmi.comm.protocol`);
- a monitor thread: a communication process that dies is reported as a WARNING fault
  and started again (same ports, same token); the machine keeps running.

In the communication process every server sees a :class:`~hmi.comm.plc_proxy.PlcViewProxy`,
a :class:`~hmi.plc_view.PlcView`, so any server written against that protocol runs
there unchanged. A server is named by an importable factory, called as
``factory(view, **kwargs)``, returning an object with ``start()`` and ``stop()`` and
optionally ``describe() -> dict`` (its address, token, ...; a ``port`` found there is
reused on restart).

Example
-------
>>> host = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer",
...                                          {"port": 0, "token": "t"})])  # doctest: +SKIP
>>> host.start()["hmi"]["url"]                                              # doctest: +SKIP
>>> host.stop()                                                             # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import json
import logging
import multiprocessing
import threading
from collections.abc import Callable
from dataclasses import replace
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any, Protocol

from hmi.comm.protocol import (
    FORCE_OPS,
    MAX_REQUEST_BYTES,
    Op,
    ProtocolError,
    decode_request,
    encode_answer,
)
from hmi.comm.server_spec import ServerSpec
from hmi.plc_view import ForceControl, OnlineChangeControl, PlcView, Snapshot
from runtime.errors import AddressInUse, PlcError, StateError
from runtime.faults import Fault, Severity
from runtime.snapshot_channel import SnapshotWriter, capacity_for

_log = logging.getLogger(__name__)

START_TIMEOUT_S = 90.0
"""Longest wait for a new process to import its servers and listen (s); longer than
the servers' own start bounds (the OPC UA server's 60 s)."""
STOP_TIMEOUT_S = 10.0
RESTART_DELAY_S = 1.0
"""Wait before starting a dead process again (s); doubled per failed start, up to 30 s."""
MAX_RESTART_DELAY_S = 30.0
POLL_S = 0.2


class SnapshotSource(PlcView, Protocol):
    """A ``PlcView`` that also pushes each published snapshot to sinks (``runtime.plc.Plc``)."""

    def add_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Call ``sink`` with every snapshot, on the cycle thread."""
        ...

    def remove_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Stop calling ``sink``."""
        ...

    def report(self, fault: Fault) -> None:
        """Raise a fault (thread-safe)."""
        ...


class CommProcessHost:
    """Runs servers in a child process fed by the PLC's snapshots.

    Parameters
    ----------
    plc
        The PLC (a :class:`SnapshotSource`).
    servers
        What to run there.
    name
        Fault source and process name (``"hmi"``).
    restart_delay_s
        First wait before a restart (s).
    """

    def __init__(self, plc: SnapshotSource, servers: list[ServerSpec], name: str = "comm",
                 restart_delay_s: float = RESTART_DELAY_S) -> None:
        if not servers:
            raise ValueError("expected at least one server")
        self._plc = plc
        self._specs = list(servers)
        self.name = name
        self._restart_delay_s = restart_delay_s
        self._writer: SnapshotWriter | None = None
        self._process: BaseProcess | None = None
        self._control: Connection | None = None
        self._bridge: threading.Thread | None = None
        self._monitor: threading.Thread | None = None
        self._stopping = threading.Event()
        self.restarts = 0
        """Times the process was started again after it died."""
        self.requests = 0
        """Requests answered for the communication process."""
        self.info: dict[str, dict[str, Any]] = {}
        """What each server's ``describe()`` said at its last start."""
        self._online_lock = threading.Lock()
        self._online_worker: threading.Thread | None = None
        self._online_ticket = 0
        self._online_outcome: tuple[int, tuple[bool, Any]] | None = None

    @property
    def pid(self) -> int | None:
        """Process id of the communication process now (None when not running)."""
        process = self._process
        return process.pid if process is not None and process.is_alive() else None

    @property
    def snapshot_writer(self) -> SnapshotWriter | None:
        """The shared-memory writer (its counters), while started."""
        return self._writer

    def start(self) -> dict[str, dict[str, Any]]:
        """Start the process; return once every server listens, with their descriptions.

        Raises
        ------
        runtime.errors.PlcError
            Already started, or a server could not start (its message).
        """
        if self._writer is not None:
            raise PlcError(f"the {self.name} process is already started")
        self._stopping.clear()
        make = getattr(self._plc, "make_snapshot", None)
        example = make() if callable(make) else self._plc.snapshot()
        writer = self._writer = SnapshotWriter(capacity_for(example))
        writer.publish(self._plc.snapshot())
        self._plc.add_snapshot_sink(writer.publish)
        try:
            self._spawn()
        except BaseException:
            self._release()
            raise
        self._monitor = threading.Thread(target=self._watch, name=f"{self.name}-monitor",
                                         daemon=True)
        self._monitor.start()
        return self.info

    def stop(self) -> None:
        """Stop the servers and the process, release the shared memory; idempotent."""
        self._stopping.set()
        monitor, self._monitor = self._monitor, None
        if monitor is not None:
            monitor.join(STOP_TIMEOUT_S)
        self._end_process()
        self._release()

    def __enter__(self) -> CommProcessHost:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- the child process --------------------------------------------------------

    def _spawn(self) -> None:
        """Start one incarnation and wait for its servers (raises PlcError on failure)."""
        from hmi.comm.child import child_main

        assert self._writer is not None
        ctx = multiprocessing.get_context("spawn")
        plc_end, child_requests = ctx.Pipe(duplex=True)
        control, child_control = ctx.Pipe(duplex=True)
        process = ctx.Process(
            target=child_main, name=f"plc-{self.name}", daemon=True,
            args=(self._writer.name, self._specs, child_requests, child_control))
        process.start()
        child_requests.close()
        child_control.close()
        self._process, self._control = process, control
        self._bridge = threading.Thread(target=self._serve, args=(plc_end,),
                                        name=f"{self.name}-requests", daemon=True)
        self._bridge.start()
        # The request thread runs Python in the PLC's process: scheduled like the cycle,
        # so that the OS never preempts it (for a browser's rendering, say) while it
        # holds the interpreter lock the cycle waits for.
        add_realtime = getattr(self._plc, "add_realtime_threads", None)
        if callable(add_realtime):
            add_realtime([self._bridge])
        try:
            message = self._wait_ready(control, process, self._stopping)
        except BaseException:
            self._end_process()
            raise
        self.info = message
        # A restart keeps the addresses the operator's pages know (a port picked as 0).
        specs = []
        for spec in self._specs:
            port = self.info.get(spec.name, {}).get("port")
            if isinstance(port, int) and "port" in spec.kwargs:
                spec = replace(spec, kwargs={**spec.kwargs, "port": port})
            specs.append(spec)
        self._specs = specs

    @staticmethod
    def _wait_ready(control: Connection, process: BaseProcess,
                    stopping: threading.Event) -> dict[str, dict[str, Any]]:
        waited = 0.0
        while not control.poll(POLL_S):
            waited += POLL_S
            if stopping.is_set():
                raise PlcError("the communication process was stopped while starting")
            if waited >= START_TIMEOUT_S:
                raise PlcError(f"the communication process did not start within "
                               f"{START_TIMEOUT_S:g} s")
        try:
            raw = control.recv_bytes(MAX_REQUEST_BYTES)
        except (EOFError, OSError) as err:
            raise PlcError(f"the communication process ended while starting "
                           f"(exit code {process.exitcode})") from err
        try:
            message = json.loads(raw)
            kind, body = message["kind"], message["body"]
        except (ValueError, KeyError, TypeError) as err:
            raise PlcError(f"the communication process sent {raw[:200]!r}") from err
        if kind == "address_in_use":
            raise AddressInUse(str(body))
        if kind != "ready" or not isinstance(body, dict):
            raise PlcError(str(body))
        return body

    def _end_process(self) -> None:
        process, control = self._process, self._control
        self._process = self._control = None
        if control is not None:
            with contextlib.suppress(OSError):
                control.send_bytes(b"stop")
        if process is not None:
            process.join(STOP_TIMEOUT_S)
            if process.is_alive():
                process.kill()  # it ignores SIGTERM (see hmi.comm.child)
                process.join(STOP_TIMEOUT_S)
            process.close()
        if control is not None:
            control.close()
        bridge, self._bridge = self._bridge, None
        if bridge is not None:
            bridge.join(STOP_TIMEOUT_S)

    def _release(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            self._plc.remove_snapshot_sink(writer.publish)
            writer.close()

    def _watch(self) -> None:
        """Body of the monitor thread: restart a process that died, with back-off."""
        delay = self._restart_delay_s
        while not self._stopping.is_set():
            process = self._process
            if process is not None:
                multiprocessing.connection.wait([process.sentinel], POLL_S)
                if process.is_alive() or self._stopping.is_set():
                    continue
                code = process.exitcode
                self._plc.report(Fault(self.name, "comm_process_died",
                                       f"the {self.name} process ended (exit code {code}); "
                                       f"starting it again", Severity.WARNING))
                self._end_process()
            if self._stopping.wait(delay):
                return
            try:
                self._spawn()
                self.restarts += 1
                delay = self._restart_delay_s
            except PlcError as err:
                if self._stopping.is_set():
                    return
                self._plc.report(Fault(self.name, "comm_restart_failed", str(err),
                                       Severity.WARNING))
                delay = min(2.0 * delay, MAX_RESTART_DELAY_S)

    # -- requests from the child ------------------------------------------------------

    def _serve(self, conn: Connection) -> None:
        """Body of the request thread: answer until the child's end closes."""
        try:
            while not self._stopping.is_set():
                if not conn.poll(POLL_S):
                    continue
                raw = conn.recv_bytes(MAX_REQUEST_BYTES)
                conn.send_bytes(self._answer(raw))
                self.requests += 1
        except (EOFError, OSError):
            pass  # the child ended (or sent an oversized request): the monitor sees it
        finally:
            conn.close()

    def _answer(self, raw: bytes) -> bytes:
        request_id = -1
        try:
            request_id, op, name, value = decode_request(raw)
            plc = self._plc
            if op is Op.STATUS:
                return encode_answer(request_id, plc.status())
            if op is Op.VARIABLE_INFO:
                return encode_answer(request_id, plc.variable_info())
            if op in FORCE_OPS:
                return encode_answer(request_id, self._answer_force(op, name, value))
            if op is Op.ONLINE_CHANGE:
                return encode_answer(request_id, self._start_online_change(value))
            if op is Op.ONLINE_CHANGE_RESULT:
                return encode_answer(request_id, self._online_change_result(value["ticket"]))
            assert name is not None  # decode_request checks it for these
            if op is Op.COMMAND:
                plc.command(name)
            else:
                plc.write_variable(name, value)
            return encode_answer(request_id)
        except ProtocolError as err:
            return encode_answer(request_id, error=err)
        except Exception as err:  # the PLC's own refusals, and anything unexpected
            if not isinstance(err, PlcError | ValueError | TypeError | PermissionError
                              | KeyError):
                _log.exception("%s request failed", self.name)
            return encode_answer(request_id, error=err)

    def _start_online_change(self, value: dict[str, Any]) -> int:
        """Start an online change on a thread of its own; its ticket.

        It loads and compiles for seconds: the request thread goes on answering the
        status and the writes meanwhile, and the child asks for the outcome
        (:meth:`_online_change_result`)."""
        plc = self._plc
        if not isinstance(plc, OnlineChangeControl):
            raise PlcError("this PLC does not support online change")
        with self._online_lock:
            worker = self._online_worker
            if worker is not None and worker.is_alive():
                raise StateError("another online change is in progress")
            self._online_ticket += 1
            ticket = self._online_ticket

            def work() -> None:
                try:
                    outcome: tuple[bool, Any] = (True, plc.online_change(
                        value["config"], value["dry_run"], str(value["by"])))
                except Exception as err:  # handed to the child with the outcome
                    outcome = (False, err)
                self._online_outcome = (ticket, outcome)

            self._online_worker = threading.Thread(target=work, name=f"{self.name}-online-change",
                                                   daemon=True)
            self._online_worker.start()
        return ticket

    def _online_change_result(self, ticket: int) -> dict[str, Any]:
        """``{"done": False}`` while ticket ``ticket`` runs, else its record (or its
        error raised)."""
        outcome = self._online_outcome
        if outcome is None or outcome[0] != ticket:
            return {"done": False}
        ok, result = outcome[1]
        if not ok:
            raise result
        return {"done": True, "record": result}

    def _answer_force(self, op: Op, name: str | None, value: Any) -> Any:
        """Forces: the list, or a force or release (``value`` checked by decode_request)."""
        plc = self._plc
        if not isinstance(plc, ForceControl):
            raise PlcError("this PLC does not support forcing")
        if op is Op.FORCES:
            return plc.force_list()
        by = str(value["by"])
        if op is Op.RELEASE_ALL:
            return plc.release_all_forces(by)
        assert name is not None  # decode_request checks it for these
        if op is Op.FORCE:
            return plc.force(name, value["value"], by)
        plc.release_force(name, by)
        return None
