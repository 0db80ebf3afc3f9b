"""``plc run``: run a project (simulated devices unless told otherwise), HMI included."""

from __future__ import annotations

import argparse

from tools.cli.project_argument import add_project_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    r = sub.add_parser("run", help="run a project (simulated devices unless told otherwise)")
    add_project_arguments(r)
    r.add_argument("--duration", type=float, metavar="S", help="run for S seconds of PLC time")
    r.add_argument("--virtual-time", action="store_true",
                   help="run on the virtual clock, as fast as the work allows")
    r.add_argument("--scenario",
                   help="helical, rotation, jig, intestine, static or resting")
    r.add_argument("--report", metavar="FILE.json", help="write the run report")
    r.add_argument("--trace", metavar="FILE.csv", help="write a Scope-like trace CSV")
    r.add_argument("--plot", metavar="FILE.png", help="draw the paths of the run")
    r.add_argument("--hmi", default="127.0.0.1:8080", metavar="HOST:PORT",
                   help="serve the web HMI here (default 127.0.0.1:8080)")
    r.add_argument("--no-hmi", action="store_true", help="do not start the web HMI")
    r.add_argument("--hmi-token", help="bearer token for HMI writes (else $PLC_HMI_TOKEN)")
    r.add_argument("--hmi-allow-host", action="append", default=[], metavar="NAME",
                   help="a host name browsers use for the HMI besides loopback and IP "
                        "addresses (repeatable)")

    r.add_argument("--opcua", metavar="HOST:PORT",
                   help="serve OPC UA at opc.tcp://HOST:PORT (else as the opcua: section says)")
    r.add_argument("--quiet", action="store_true", help="no live status line")
    r.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.run.session import RunOptions, run_project

    options = RunOptions(
        config=args.config, overrides=args.overrides, duration_s=args.duration,
        virtual_time=args.virtual_time, scenario=args.scenario, report=args.report,
        trace=args.trace, plot=args.plot, hmi=None if args.no_hmi else args.hmi,
        hmi_token=args.hmi_token, hmi_allow_hosts=args.hmi_allow_host, opcua=args.opcua,
        quiet=args.quiet,
    )
    return run_project(options)
