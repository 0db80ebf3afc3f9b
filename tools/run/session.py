"""``plc run``: build the PLC, start the simulated devices and the HMI, run, report."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.builder import attach_trace, make_clock
from runtime.plc import Plc, PlcState
from tools.commands.console import EXIT_CONFIG, EXIT_FAIL, EXIT_OK
from tools.run.axis_plot import AxisPlot
from tools.run.project_loading import load
from tools.run.report import base_report, summary_lines
from tools.run.startup_probe import StartupProbe
from tools.run.stop_signals import StopSignals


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
    hmi_allow_hosts: list[str] = field(default_factory=list)
    opcua: str | None = None
    """``--opcua HOST:PORT``; else the ``opcua:`` section decides (off unless enabled)."""
    quiet: bool = False


def run_project(opts: RunOptions) -> int:
    """Run a project as ``plc run`` does; returns the exit code.

    Exit codes: 0 when the PLC ends in RUN or STOP (also when SIGINT, SIGTERM or
    SIGHUP ended the run), 1 when it ends in ERROR, 2 for configuration errors
    (raised as ConfigError to the caller).
    """
    from tools.run.opcua_launch import start_opcua
    from tools.simulation.machine import SimulatedMachine
    from tools.simulation.project_simulation import running_plc, simulation_of

    overrides = list(opts.overrides)
    project = load(opts.config, overrides)
    from tools.calibration.output import stamp_calibration_ages

    stamp_calibration_ages(project)
    clock = make_clock(project, opts.virtual_time)
    simulation = simulation_of(project, clock, opts.scenario)
    machine = simulation if isinstance(simulation, SimulatedMachine) else None
    if opts.scenario and machine is None:
        print(f"plc: --scenario needs a project with a simulation section; "
              f"{opts.config} has none", file=sys.stderr)
        return 2
    if opts.plot and machine is None and not project.axes:
        print(f"plc: --plot draws the simulated machine's paths or the axes' moves; "
              f"{opts.config} has no simulation section and no axes", file=sys.stderr)
        return 2
    duration = opts.duration_s
    if duration is None and machine is not None and opts.scenario:
        duration = machine.scenario_duration_s()
    if duration is None and opts.virtual_time:
        print("plc: --virtual-time needs --duration or --scenario", file=sys.stderr)
        return 2
    server: Any = None
    opcua_server: Any = None
    with StopSignals() as stop, running_plc(project, clock, simulation) as plc:
        from tools.run.online_change_service import OnlineChangeService

        online = OnlineChangeService(plc, project, opts.config, overrides)
        online.install()
        modbus_server = _start_modbus_server(plc, project)
        try:
            stop.attach(plc)
            attach_trace(plc, project, opts.trace)
            axis_plot = (AxisPlot(plc, project) if opts.plot and machine is None
                         else None)
            if opts.hmi and not stop.requested:
                server = _start_hmi(plc, project, opts)
            if not stop.requested:
                opcua_server = start_opcua(plc, project, opts.opcua, opts.config)
            t0 = time.perf_counter()
            if not opts.quiet:
                from tools.calibration.output import calibration_status_lines

                for line in calibration_status_lines(project):
                    print(f"plc: {line}", file=sys.stderr)
                clock_name = "virtual" if opts.virtual_time else "real"
                print(f"plc: running {opts.config} on the {clock_name} clock"
                      + (f" for {duration:g} s" if duration else " until Ctrl-C")
                      + (f", scenario {opts.scenario}" if opts.scenario else ""), file=sys.stderr)
            # On the real clock the first half second tells whether this machine can
            # run the project at all (tools/run/startup_probe.py).
            probe = None if opts.virtual_time else StartupProbe(plc)
            plc.run(duration, None if opts.quiet else _progress(duration), 1.0, until=probe)
            if probe is not None and probe.verdict is not None:
                if not opts.quiet:
                    sys.stderr.write("\n" if sys.stderr.isatty() else "")
                print(f"plc: {probe.verdict}", file=sys.stderr)
                plc.shut_down()
                return EXIT_CONFIG
            wall = time.perf_counter() - t0
            if not opts.quiet:
                sys.stderr.write("\n" if sys.stderr.isatty() else "")
                if stop.received is not None:
                    print(f"plc: {stop.received.name} received: stopped after the cycle "
                          "in progress; safe state, report and trace follow", file=sys.stderr)
            report = base_report(plc, plc.scheduler.deadline_s(plc.ticks), wall)
            if stop.received is not None:
                report["stopped_by"] = stop.received.name
            if online.history:
                report["online_changes"] = online.report()
            if simulation is not None:
                report.update(simulation.report())
            if opts.plot:
                if machine is not None:
                    machine.plot(opts.plot)
                elif axis_plot is not None:
                    axis_plot.draw(opts.plot, Path(opts.config).stem)
                print(f"plc: wrote {opts.plot}", file=sys.stderr)
            # The run's figures above cover the run; the stop is reported on its own.
            shutdown = plc.shut_down()
            report["shutdown"] = shutdown.as_dict()
            report["devices"] = plc.status()["devices"]
            if not shutdown.safe_state_reached:
                print(f"plc: warning: not every device reported its safe state within "
                      f"{shutdown.duration_s:g} s of the stop", file=sys.stderr)
            if opts.report:
                Path(opts.report).write_text(json.dumps(report, indent=2, default=_json) + "\n")
            for line in summary_lines(report):
                print(line)
            if opts.report:
                print(f"report: {opts.report}")
            return EXIT_FAIL if plc.state is PlcState.ERROR else EXIT_OK
        finally:
            if opcua_server is not None:
                opcua_server.stop()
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
    from hmi.comm.host import CommProcessHost
    from hmi.comm.server_spec import ServerSpec

    # In a process of its own, as the HMI: a Modbus master polling hard costs the
    # cycle nothing; writes come back through the same checks and boundary rule.
    host = CommProcessHost(plc, [ServerSpec("modbus_server", "hmi.modbus.server:PlcModbusServer",
                                            {"section": dict(section)})],
                           name="modbus_server")
    from runtime.errors import AddressInUse

    address = f"{section.get('host', '127.0.0.1')}:{section.get('port', 1502)}"
    try:
        info = host.start()
    except AddressInUse as err:
        raise AddressInUse(
            f"{address} is already in use (another plc run of this project, or another "
            f"program?): the PLC's Modbus TCP server (section modbus_server) wants it; "
            f"move it with --set modbus_server.port=PORT ({err})") from err
    port = info.get("modbus_server", {}).get("port", section.get("port"))
    print(f"plc: Modbus TCP server on {section.get('host', '127.0.0.1')}:{port}",
          file=sys.stderr)
    return host


def _start_hmi(plc: Plc, project: Any, opts: RunOptions) -> Any:
    """Start the HMI on ``--hmi HOST:PORT`` in its own process and print the link.

    The server runs in a communication process (:mod:`hmi.comm.host`), so that
    nothing it does in Python delays the cycle; a crashed HMI process is reported as a
    WARNING fault and started again on the same address with the same token.

    Raises
    ------
    ConfigError
        ``--hmi`` is not ``HOST:PORT`` with a port in 0..65535 (exit 2).
    PlcError
        The address cannot be bound (port in use, host not local): one line, exit 1.
    """
    from hmi.comm.host import CommProcessHost
    from hmi.comm.server_spec import ServerSpec
    from hmi.web.auth import network_exposure_problem, resolve_token
    from hmi.web.layout import HmiLayout
    from runtime.errors import AddressInUse, ConfigError, PlcError
    from tools.run.project_loading import check_hmi_names

    check_hmi_names(project, plc.variable_info())
    host, _, port_s = (opts.hmi or "").rpartition(":")
    host = host.strip("[]")  # [::1]:8080
    try:
        port = int(port_s)
        if not 0 <= port <= 65535:
            raise ValueError(port)
    except ValueError:
        raise ConfigError([f"--hmi:1:1: hmi: expected HOST:PORT with a port in 0..65535, "
                           f"found {opts.hmi!r}"]) from None
    host = host or "127.0.0.1"
    problem = network_exposure_problem(host, opts.hmi_token)
    if problem is not None:
        raise ConfigError([f"--hmi:1:1: hmi: {problem}"])
    layout = project.section("hmi")
    HmiLayout.from_dict(layout)  # a bad layout is refused here, not in the child
    # Resolved once here, so that a restarted HMI process keeps the operator's link.
    token = resolve_token(opts.hmi_token)
    spec = ServerSpec("hmi", "hmi.web.server:HmiServer", {
        "layout": layout, "host": host, "port": port, "token": token,
        "allow_hosts": list(opts.hmi_allow_hosts)})
    server = CommProcessHost(plc, [spec], name="hmi")
    try:
        info = server.start()["hmi"]
    except AddressInUse as err:
        raise AddressInUse(
            f"{host}:{port} is already in use (another plc run, or another program?): the "
            f"HMI wants it; move it with --hmi HOST:PORT, or run without it: --no-hmi "
            f"({err})") from err
    except PlcError as err:
        raise PlcError(f"{err} (choose another address with --hmi HOST:PORT, or --no-hmi)"
                       ) from err
    # The page takes the token from the fragment (never sent to the server) and forgets
    # it from the address bar.
    print(f"plc: HMI at {info['url']}#token={info['token']}", file=sys.stderr)
    from hmi.web.origin_policy import is_loopback

    if not is_loopback(host):
        print(f"plc: WARNING: the HMI listens on {opts.hmi} and is REACHABLE FROM THE "
              f"NETWORK; anyone who has the token can stop and command this machine.\n"
              f"plc: WARNING: browsers may use IP addresses, this machine's name and the "
              f"names given with --hmi-allow-host or hmi.allow_hosts.", file=sys.stderr)
    return server


def _progress(duration: float | None) -> Any:
    from tools.commands.console import progress_line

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
