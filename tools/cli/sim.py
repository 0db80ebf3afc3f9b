"""``plc sim adc|drives|canopen|coupler``: one simulated device as its own process."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    s = sub.add_parser("sim", help="run a simulated device alone, as its own process")
    ssub = s.add_subparsers(dest="device", required=True, metavar="DEVICE")
    sa = ssub.add_parser("adc", help="the simulated Modbus analog-input module")
    add_project_arguments(sa)
    sa.add_argument("--host", default="127.0.0.1")
    sa.add_argument("--port", type=int)
    sa.add_argument("--scenario", default="static")
    sa.add_argument("--duration", type=float, help="stop after S seconds")
    sd = ssub.add_parser("drives", help="the simulated CiA 402 winch drives")
    add_project_arguments(sd)
    sd.add_argument("--bus", choices=("canopen", "modbus"), default="canopen")
    sd.add_argument("--interface", help="python-can interface (default: from the YAML)")
    sd.add_argument("--channel", help="CAN channel (default: from the YAML)")
    sd.add_argument("--host", default="127.0.0.1", help="Modbus host (--bus modbus)")
    sd.add_argument("--port", type=int, help="Modbus port (--bus modbus)")
    sd.add_argument("--duration", type=float, help="stop after S seconds")
    sc = ssub.add_parser("canopen", help="every node of the project's CANopen device "
                                         "(CiA 402 drives, CiA 401 I/O modules)")
    add_project_arguments(sc)
    sc.add_argument("--device", dest="device_name", help="canopen device (default: the first)")
    sc.add_argument("--interface", help="python-can interface (default: from the YAML)")
    sc.add_argument("--channel", help="CAN channel (default: from the YAML)")
    sc.add_argument("--duration", type=float, help="stop after S seconds")
    sm = ssub.add_parser("coupler", help="a Modbus TCP I/O coupler serving a modbus device")
    add_project_arguments(sm)
    sm.add_argument("--device", dest="device_name", help="modbus device (default: the first)")
    sm.add_argument("--host", default="127.0.0.1")
    sm.add_argument("--port", type=int, help="default: the device's port")
    sm.add_argument("--duration", type=float, help="stop after S seconds")
    s.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.sim import sim_adc, sim_canopen, sim_coupler, sim_drives

    if args.device == "adc":
        return int(sim_adc(args))
    if args.device == "canopen":
        return int(sim_canopen(args))
    if args.device == "coupler":
        return int(sim_coupler(args))
    return int(sim_drives(args))
