"""``plc run``: build the PLC, start the simulated machine and the HMI, run, report."""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

from io_config.builder import attach_trace, make_clock
from runtime.plc import Plc, PlcState
from tools.project_loading import load
from tools.report import base_report, summary_lines


@dataclass
class RunOptions:
    """What the command line asked for."""

    config: str
    overrides: list[str] = field(default_factory=list)
    duration_s: float | None = None
    virtual_time: bool = False
    scenario: str | None = None
    report: str | None = None
    trace: str | None = None
    plot: str | None = None
    hmi: str | None = "127.0.0.1:8080"
    hmi_token: str | None = None
    quiet: bool = False


def run_project(opts: RunOptions) -> int:
    """Run a project as ``plc run`` does; returns the exit code.

    Exit codes: 0 when the PLC ends in RUN or STOP, 1 when it ends in ERROR,
    2 for configuration errors (raised as ConfigError to the caller), 130 on Ctrl-C.
    """
    from tools.device_simulation import DeviceSimulation, started
    from tools.machine import SimulatedMachine, running_plc

    overrides = list(opts.overrides)
    project = load(opts.config, overrides)
    clock = make_clock(project, opts.virtual_time)
    machine = SimulatedMachine.from_project(project, opts.scenario, clock)
    if opts.scenario and machine is None:
        print(f"plc: --scenario needs a project with a simulation section; "
              f"{opts.config} has none", file=sys.stderr)
        return 2
    duration = opts.duration_s
    if duration is None and machine is not None and opts.scenario:
        duration = machine.scenario_duration_s()
    if duration is None and opts.virtual_time:
        print("plc: --virtual-time needs --duration or --scenario", file=sys.stderr)
        return 2
    server: Any = None
    interrupted = threading.Event()
    devices = DeviceSimulation.from_project(project) if machine is None else None
    with started(devices), running_plc(project, clock, machine) as plc:
        if devices is not None:
            devices.attach(plc)
        modbus_server = _start_modbus_server(plc, project)
        try:
            attach_trace(plc, project, opts.trace)
            if opts.hmi:
                server = _start_hmi(plc, project, opts)
            previous = _install_sigint(plc, interrupted)
            t0 = time.perf_counter()
            if not opts.quiet:
                clock_name = "virtual" if opts.virtual_time else "real"
                print(f"plc: running {opts.config} on the {clock_name} clock"
                      + (f" for {duration:g} s" if duration else " until Ctrl-C")
                      + (f", scenario {opts.scenario}" if opts.scenario else ""), file=sys.stderr)
            plc.run(duration, None if opts.quiet else _progress(duration), 1.0)
            wall = time.perf_counter() - t0
            signal.signal(signal.SIGINT, previous)
            if not opts.quiet:
                sys.stderr.write("\n" if sys.stderr.isatty() else "")
            report = base_report(plc, plc.scheduler.deadline_s(plc.ticks), wall)
            if machine is not None:
                report.update(machine.report())
                if opts.plot:
                    machine.plot(opts.plot)
                    print(f"plc: wrote {opts.plot}", file=sys.stderr)
            if opts.report:
                Path(opts.report).write_text(json.dumps(report, indent=2, default=_json) + "\n")
            for line in summary_lines(report):
                print(line)
            if opts.report:
                print(f"report: {opts.report}")
            if interrupted.is_set():
                return 130
            return 1 if plc.state is PlcState.ERROR else 0
        finally:
            if server is not None:
                server.stop()
            if modbus_server is not None:
                modbus_server.stop()


def _start_modbus_server(plc: Plc, project: Any) -> Any:
    """Serve the ``modbus_server`` section's variables, when the section is enabled.

    Raises
    ------
    PlcError
        The address cannot be bound: one line, exit 1.
    """
    section = project.section("modbus_server")
    if not section or not section.get("enabled", True):
        return None
    from hmi.modbus_server import PlcModbusServer
    from runtime.errors import PlcError

    server = PlcModbusServer(plc, section)
    try:
        port = server.start()
    except OSError as err:
        raise PlcError(f"modbus_server: cannot listen on {section.get('host')}:"
                       f"{section.get('port')}: {err}") from err
    print(f"plc: Modbus TCP server on {section.get('host')}:{port}", file=sys.stderr)
    return server


def _start_hmi(plc: Plc, project: Any, opts: RunOptions) -> Any:
    """Start the HMI on ``--hmi HOST:PORT`` and print the link that opens it authorised.

    Raises
    ------
    ConfigError
        ``--hmi`` is not ``HOST:PORT`` with a port in 0..65535 (exit 2).
    PlcError
        The address cannot be bound (port in use, host not local): one line, exit 1.
    """
    from hmi.server import HmiServer
    from runtime.errors import ConfigError, PlcError

    host, _, port_s = (opts.hmi or "").rpartition(":")
    host = host.strip("[]")  # [::1]:8080
    try:
        port = int(port_s)
        if not 0 <= port <= 65535:
            raise ValueError(port)
    except ValueError:
        raise ConfigError([f"--hmi:1:1: hmi: expected HOST:PORT with a port in 0..65535, "
                           f"found {opts.hmi!r}"]) from None
    server = HmiServer(plc, project.section("hmi"), host=host or "127.0.0.1", port=port,
                       token=opts.hmi_token)
    try:
        server.start()
    except PlcError as err:
        raise PlcError(f"{err} (choose another address with --hmi HOST:PORT, or --no-hmi)"
                       ) from err
    # The page takes the token from the fragment (never sent to the server) and forgets
    # it from the address bar.
    print(f"plc: HMI at {server.url}#token={server.token}", file=sys.stderr)
    return server


def _install_sigint(plc: Plc, flag: threading.Event) -> Any:
    def handler(signum: int, frame: FrameType | None) -> None:
        flag.set()
        plc.request_stop()

    return signal.signal(signal.SIGINT, handler)


def _progress(duration: float | None) -> Any:
    from tools.cli import progress_line

    def show(plc: Plc) -> None:
        status = plc.status()
        parts = [f"t={plc.time_s:8.2f} s"]
        if duration:
            parts.append(f"{100.0 * plc.time_s / duration:5.1f}%")
        parts.append(f"state={status['plc_state']}")
        for name, t in status["tasks"].items():
            parts.append(f"{name}: {t['cycles']} cycles, exec p50 {t['exec_ms']['p50']:.2f} "
                         f"p99 {t['exec_ms']['p99']:.2f} ms, overruns {t['overruns']}")
        active = [f for f in status["faults"] if not f["acknowledged"]]
        if active:
            parts.append(f"faults={len(active)} (last: {active[-1]['code']})")
        progress_line("  ".join(parts))

    return show


def _json(value: Any) -> Any:
    try:
        import numpy as np

        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, np.ndarray):
            return value.tolist()
    except ImportError:
        pass
    return str(value)
