"""``plc sim adc|drives|canopen|coupler``: one simulated device as its own process.

Both serve the register map and node ids of the project, so that any master (ours on a
hardware project, or another vendor's) can be commissioned against them. They run until
Ctrl-C or ``--duration``.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from types import FrameType
from typing import Any

from io_config.project import DeviceSpec, Project
from runtime.errors import ConfigError
from tools.run.project_loading import load


def _device(project: Project, kinds: tuple[str, ...], what: str) -> DeviceSpec:
    for dev in project.devices.values():
        if dev.driver.kind in kinds:
            return dev
    raise ConfigError([f"{project.path}:1:1: devices: expected a {what} device "
                       f"(driver {' or '.join(kinds)}), found none"])


def _named(project: Project, name: str | None, kind: str, what: str) -> DeviceSpec:
    if name is None:
        return _device(project, (kind,), what)
    dev = project.devices.get(name)
    if dev is None or dev.driver.kind != kind:
        raise ConfigError([f"{project.path}:1:1: devices.{name}: expected a {what} device "
                           f"(driver {kind})"])
    return dev


def _stop_event(duration: float | None) -> threading.Event:
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    if duration is not None:
        timer = threading.Timer(duration, stop.set)
        timer.daemon = True
        timer.start()
    return stop


def sim_adc(args: argparse.Namespace) -> int:
    """Serve the project's Modbus ADC module, its counts from the physics twin."""
    from runtime.clock import RealClock
    from tools.sim.modbus_adc import run_adc_simulator
    from tools.simulation.machine import SimulatedMachine

    project = load(args.config, args.overrides)
    dev = _device(project, ("modbus_ai",), "Modbus analog-input")
    port = args.port if args.port is not None else int(dev.settings.get("port", 502))
    counts_source: Any = None
    machine = SimulatedMachine.from_project(project, args.scenario, RealClock(), force=True)
    if machine is not None:
        twin = machine.twin

        def counts(t_s: float) -> Any:
            # Alone, the module has no drives to follow: the array stays at home.
            twin.step(t_s, [0.0, 0.0, 0.0, 0.0])
            return twin.adc_counts()

        counts_source = counts
    print(f"plc sim adc: {dev.name} on {args.host}:{port}, device id "
          f"{dev.settings.get('device_id', 1)}, scenario {args.scenario} (Ctrl-C stops)",
          file=sys.stderr)
    run_adc_simulator(dev.settings, args.host, port, counts_source, _stop_event(args.duration))
    return 0


def sim_drives(args: argparse.Namespace) -> int:
    """Serve the project's CiA 402 drives on CANopen or Modbus TCP."""
    project = load(args.config, args.overrides)
    stop = _stop_event(args.duration)
    if args.bus == "canopen":
        from tools.sim.canopen_drive import run_drive_simulator

        dev = _device(project, ("canopen",), "CANopen")
        nodes = {n: d["node_id"] for n, d in dev.settings["drives"].items()}
        print(f"plc sim drives: {len(nodes)} CiA 402 drives {nodes} on "
              f"{args.interface or dev.settings.get('interface')}:"
              f"{args.channel or dev.settings.get('channel')} (Ctrl-C stops)", file=sys.stderr)
        run_drive_simulator(dev.settings, args.interface, args.channel, stop)
        return 0
    from tools.sim.modbus_drive import run_drive_simulator as run_modbus

    dev = _device(project, ("modbus_drives",), "Modbus drive")
    port = args.port if args.port is not None else 0
    print(f"plc sim drives: Modbus TCP drives of {dev.name} on {args.host} (Ctrl-C stops)",
          file=sys.stderr)
    t0 = time.perf_counter()
    run_modbus(dev.settings, args.host, port, stop)
    print(f"plc sim drives: stopped after {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


def sim_canopen(args: argparse.Namespace) -> int:
    """Serve every node of a ``canopen`` device (drives and CiA 401 I/O modules)."""
    from tools.sim.canopen_drive import run_drive_simulator

    project = load(args.config, args.overrides)
    dev = _named(project, args.device_name, "canopen", "CANopen")
    nodes = {n: d["node_id"] for group in ("drives", "nodes")
             for n, d in (dev.settings.get(group) or {}).items()}
    print(f"plc sim canopen: nodes {nodes} of {dev.name} on "
          f"{args.interface or dev.settings.get('interface')}:"
          f"{args.channel or dev.settings.get('channel')} (Ctrl-C stops)", file=sys.stderr)
    run_drive_simulator(dev.settings, args.interface, args.channel, _stop_event(args.duration))
    return 0


def sim_coupler(args: argparse.Namespace) -> int:
    """Serve a ``modbus`` device's unit ids as a Modbus TCP I/O coupler."""
    from tools.sim.modbus_coupler import run_coupler_simulator

    project = load(args.config, args.overrides)
    dev = _named(project, args.device_name, "modbus", "Modbus")
    port = args.port if args.port is not None else int(dev.settings.get("port", 502))
    print(f"plc sim coupler: {dev.name} on {args.host}:{port} (Ctrl-C stops)", file=sys.stderr)
    run_coupler_simulator(dev.settings, args.host, port, _stop_event(args.duration))
    return 0
