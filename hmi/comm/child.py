"""Body of the communication process started by :class:`hmi.comm.host.CommProcessHost`.

It builds one :class:`~hmi.comm.plc_proxy.PlcViewProxy`, starts every server on it, tells
the PLC process what they listen on, and runs until the PLC process says ``stop`` or
goes away (its pipe closes), then stops the servers. Ctrl-C, SIGTERM and SIGHUP are the
PLC process's to handle: sent to the whole process group they reach this process too,
and are ignored here (it ends when the PLC process tells it, or is gone).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import logging
import os
import signal
from multiprocessing.connection import Connection
from typing import Any

from hmi.comm.plc_proxy import PlcViewProxy
from hmi.comm.server_spec import ServerSpec
from runtime.errors import is_address_in_use
from runtime.snapshot_channel import SnapshotReader

_log = logging.getLogger(__name__)

PARENT_CHECK_S = 1.0
"""How often the process checks that the PLC process is still its parent (s)."""
NICE = 5
"""Added niceness: under load the machine's own threads (drivers, simulators) come
before the pages; the HMI gets what is left, which is plenty at 10 Hz."""


def load_factory(path: str) -> Any:
    """The callable named ``"package.module:name"``.

    Raises
    ------
    ValueError
        Not of that form, or nothing callable there.
    """
    module_name, _, attr = path.partition(":")
    if not module_name or not attr:
        raise ValueError(f"expected a server factory as 'module:callable', found {path!r}")
    try:
        factory = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"cannot load the server factory {path!r}: {err}") from err
    if not callable(factory):
        raise ValueError(f"the server factory {path!r} is not callable")
    return factory


def _send(control: Connection, kind: str, body: Any) -> None:
    control.send_bytes(json.dumps({"kind": kind, "body": body}).encode())


def child_main(snapshot_block: str, specs: list[ServerSpec], requests: Connection,
               control: Connection) -> None:
    """Run the servers of ``specs`` until told to stop (the process's target)."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_IGN)
    with contextlib.suppress(OSError):
        os.nice(NICE)
    logging.basicConfig(level=logging.WARNING, format="plc-comm: %(levelname)s %(message)s")
    parent = os.getppid()
    view = PlcViewProxy(SnapshotReader(snapshot_block), requests)
    started: list[Any] = []
    try:
        info: dict[str, Any] = {}
        for spec in specs:
            try:
                server = load_factory(spec.factory)(view, **spec.kwargs)
                server.start()
            except Exception as err:  # handed to the PLC process, which raises it
                _send(control, "address_in_use" if is_address_in_use(err) else "failed",
                      str(err))
                return
            started.append(server)
            describe = getattr(server, "describe", None)
            info[spec.name] = describe() if callable(describe) else {}
        _send(control, "ready", info)
        while os.getppid() == parent:
            try:
                if control.poll(PARENT_CHECK_S):
                    control.recv_bytes(64)
                    break  # "stop" (the only message the PLC process sends)
            except (EOFError, OSError):
                break
    finally:
        for server in reversed(started):
            try:
                server.stop()
            except Exception:
                _log.exception("stopping %r failed", server)
        view.close()
        control.close()
