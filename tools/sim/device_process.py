"""The simulated devices in a process of their own, linked to the PLC as real devices are.

``simulation.devices: processes`` runs the :class:`~tools.sim.device_host.DeviceHost`
in a child process, so that the simulators and the twin never hold the PLC process's
interpreter lock. The PLC reaches them the way it reaches hardware:

- Modbus TCP on 127.0.0.1 (the ADC module, Modbus drives), as in-process;
- CAN through python-can-remote: the child serves its CAN channel over a WebSocket
  on 127.0.0.1 (``can_remote.server.RemoteServer``) and the PLC's CANopen master
  opens python-can's ``remote`` interface on it. python-can's ``virtual`` bus does not
  cross processes, and ``udp_multicast`` needs a private network namespace to be safe
  on a shared host; the remote bridge needs neither.

One exchange per cycle crosses a pipe: :meth:`DeviceProcess.begin_step` (from the
task's input hook: advance the twin to the cycle's time and load the Hall counts),
computed by the child while the PLC runs its blocks, and :meth:`DeviceProcess.end_step`
(from the publish hook, before the read that must see those counts is sent), answered
with the ground truth. The order of events on the wire is the in-process one, so a
virtual-clock run gives the same report in both modes.
The child dies with its parent (daemon process); if it dies first, the PLC's drivers
see what they would see of dead hardware (timeouts, lost heartbeats) and the machine
goes to its safe state; :meth:`step` then returns the last truth and says why once.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from runtime.errors import DriverError
from tools.sim.device_host import DeviceHost, DeviceHostSpec
from tools.twin.plant import TruthSample

START_TIMEOUT_S = 60.0
"""Longest wait for the child to import, start its simulators and report (s)."""

CALL_TIMEOUT_S = 10.0
"""Longest wait for one answer of a running child (s, real time)."""

CALLS = frozenset({"step", "mean_baseline_counts", "set_magnet_present"})
"""The :class:`DeviceHost` methods the parent may call in the child."""


def _serve_can(channel: str) -> tuple[Any, int]:
    """Serve the in-process virtual CAN ``channel`` on a WebSocket on 127.0.0.1."""
    from can_remote.server import RemoteServer

    server = RemoteServer(host="127.0.0.1", port=0, interface="virtual", channel=channel)
    thread = threading.Thread(target=server.serve_forever, name="sim-can-remote",
                              daemon=True)
    thread.start()
    return server, int(server.server_port)


def _child(conn: Connection, spec: DeviceHostSpec, realtime_priority: int | None) -> None:
    """The child's main: start the host, then answer calls until ``stop`` or EOF."""
    if realtime_priority is not None:
        # Threads started from here inherit the policy: the simulators are scheduled
        # like the devices' own processors would be, never starved by a busy host.
        with contextlib.suppress(OSError, AttributeError):
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(realtime_priority))
    host = DeviceHost(spec)
    servers: list[Any] = []
    try:
        settings = host.start()
        for drive in spec.drives:
            if drive.kind != "canopen":
                continue
            channel = str(drive.settings.get("channel", "plc_can0"))
            server, port = _serve_can(channel)
            servers.append(server)
            settings.setdefault(drive.name, {}).update(
                {"interface": "remote", "channel": f"ws://127.0.0.1:{port}/"})
        conn.send(("ok", settings))
    except Exception as err:  # reported to the parent, which raises it as a DriverError
        conn.send(("error", f"{type(err).__name__}: {err}"))
        host.stop()
        return
    try:
        while True:
            try:
                method, args = conn.recv()
            except (EOFError, OSError):
                break
            if method == "stop":
                break
            if method not in CALLS:
                conn.send(("error", f"unknown call {method!r}"))
                continue
            try:
                conn.send(("ok", getattr(host, method)(*args)))
            except Exception as err:
                conn.send(("error", f"{type(err).__name__}: {err}"))
    finally:
        for server in servers:
            server.shutdown()
            server.server_close()
        host.stop()
        with contextlib.suppress(OSError):
            conn.send(("ok", None))


class DeviceProcess:
    """A :class:`DeviceHost` in a child process; the same calls, through a pipe.

    Parameters
    ----------
    spec
        The machine's devices and twin.
    realtime_priority
        SCHED_FIFO priority of the child (real clock, when the PLC is granted it);
        None leaves it at normal priority.
    """

    def __init__(self, spec: DeviceHostSpec, realtime_priority: int | None = None) -> None:
        self.spec = spec
        self._priority = realtime_priority
        self._conn: Connection | None = None
        self._process: Any = None
        self._last_truth: TruthSample | None = None
        self._step_pending = False
        self._magnet_present: bool | None = None  # set before start
        self.lost: str | None = None
        """Why the child stopped answering (None while it answers)."""
        self.threads: list[threading.Thread] = []  # none in this process

    @property
    def pid(self) -> int | None:
        """Process id of the child (None before :meth:`start`)."""
        return None if self._process is None else int(self._process.pid)

    def start(self) -> dict[str, dict[str, Any]]:
        """Start the child and its simulators; the settings that reach them.

        Raises
        ------
        DriverError
            When the child does not start or its simulators fail.
        """
        ctx = multiprocessing.get_context("spawn")
        parent, child = ctx.Pipe()
        self._process = ctx.Process(target=_child, args=(child, self.spec, self._priority),
                                    name="plc-sim-devices", daemon=True)
        self._process.start()
        child.close()
        self._conn = parent
        status, value = self._answer(START_TIMEOUT_S, "start")
        if status != "ok":  # "error" (the child's message) or "lost"
            self.stop()
            raise DriverError(f"simulated devices (own process): {value}")
        if self._magnet_present is not None:
            self._call("set_magnet_present", self._magnet_present)
        return dict(value)

    def _answer(self, timeout_s: float, what: str) -> tuple[str, Any]:
        conn = self._conn
        if conn is None:
            return "lost", "not started"
        try:
            if not conn.poll(timeout_s):
                return "lost", f"no answer to {what} within {timeout_s:g} s"
            status, value = conn.recv()
        except (EOFError, OSError) as err:
            return "lost", f"the device process ended ({type(err).__name__})"
        return str(status), value

    def _call(self, method: str, *args: Any) -> Any:
        if self._step_pending:
            self.end_step()
        if self.lost is not None or self._conn is None:
            raise DriverError(f"simulated devices: {self.lost or 'not started'}")
        try:
            self._conn.send((method, args))
        except OSError as err:
            self.lost = f"the device process ended ({err})"
            raise DriverError(f"simulated devices: {self.lost}") from None
        status, value = self._answer(CALL_TIMEOUT_S, method)
        if status == "lost":
            self.lost = str(value)
        if status != "ok":
            raise DriverError(f"simulated devices: {value}")
        return value

    def step(self, now_s: float) -> TruthSample:
        """Advance the twin in the child; the truth, or the last one once it is gone."""
        self.begin_step(now_s)
        return self.end_step()

    def begin_step(self, now_s: float) -> None:
        """Send the step to ``now_s`` (s) and return at once: the child computes the
        twin while the PLC runs its blocks; :meth:`end_step` takes the answer."""
        if self._step_pending:
            self.end_step()
        if self.lost is not None or self._conn is None:
            return
        try:
            self._conn.send(("step", (now_s,)))
        except OSError as err:
            self.lost = f"the device process ended ({err})"
            return
        self._step_pending = True

    def end_step(self) -> TruthSample:
        """The truth of the step sent by :meth:`begin_step` (the Hall counts are loaded
        when this returns); the last truth once the child is gone.

        Raises
        ------
        DriverError
            When the child never answered a step.
        """
        if self._step_pending:
            self._step_pending = False
            status, value = self._answer(CALL_TIMEOUT_S, "step")
            if status == "ok":
                self._last_truth = value
            elif status == "lost":
                self.lost = str(value)
        if self._last_truth is None:
            raise DriverError(f"simulated devices: {self.lost or 'no step answered'}")
        return self._last_truth

    def mean_baseline_counts(self, samples: int) -> np.ndarray:
        """Mean of ``samples`` readings without the magnet, (n,) counts (float)."""
        return np.asarray(self._call("mean_baseline_counts", samples), dtype=float)

    def set_magnet_present(self, present: bool) -> None:
        """Put the magnet on the bed or take it away (baseline capture); before
        :meth:`start`, the child starts that way."""
        if self._process is None:
            self._magnet_present = present
            return
        self._call("set_magnet_present", present)

    def kill(self) -> None:
        """Kill the child at once (a power cut of the devices; for tests)."""
        if self._process is not None and self._process.is_alive():
            self._process.kill()
            self._process.join(5.0)

    def stop(self) -> None:
        """Stop the simulators and the child (idempotent)."""
        self._step_pending = False
        conn, self._conn = self._conn, None
        if conn is not None:
            with contextlib.suppress(OSError, EOFError):
                conn.send(("stop", ()))
                if conn.poll(5.0):
                    conn.recv()
            conn.close()
        process, self._process = self._process, None
        if process is not None:
            process.join(5.0)
            if process.is_alive():
                process.kill()
                process.join(5.0)
