"""The ``plc`` command line: validate, run, check-cycle, estimate, sim, bench, baseline,
calibrate, retain, st, opcua-user, force."""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from runtime.errors import AddressInUse, ConfigError, PlcError
from tools.console import EXIT_CONFIG, EXIT_FAIL, EXIT_INTERRUPTED, EXIT_OK


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="plc", description="A soft PLC (IEC 61131-3 style) configured in YAML: CANopen "
                                "and Modbus devices, function blocks, tasks, web HMI.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add_config(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("config", help="project YAML file")
        sp.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY.PATH=VALUE", help="override a value of the project")

    v = sub.add_parser("validate", help="check a project; exit 2 with FILE:LINE:COL errors")
    add_config(v)

    r = sub.add_parser("run", help="run a project (simulated devices unless told otherwise)")
    add_config(r)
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

    c = sub.add_parser("check-cycle", help="real-time compliance against the YAML budgets")
    add_config(c)
    c.add_argument("--cycles", type=int, default=1000,
                   help="counted cycles of the fastest task (default 1000)")
    c.add_argument("--warmup", type=int, default=0, metavar="N",
                   help="run N more cycles first and leave them out of every figure")
    c.add_argument("--repeat", type=int, default=1, metavar="K",
                   help="repeat the run K times; verdict on the worst run, spread reported")
    c.add_argument("--report", metavar="FILE.json", help="write the JSON report")
    c.add_argument("--junit", metavar="FILE.xml",
                   help="write JUnit XML: one test case per task and budget")
    c.add_argument("--plot", metavar="FILE.png",
                   help="draw each task's exec-time and lateness histograms with budgets")
    c.add_argument("--load", dest="loads", action="append", default=[],
                   metavar="cpu:N|io|hmi",
                   help="run beside a load: N busy processes, disk writes, or the HMI in "
                   "headless Chromium (repeatable)")
    c.add_argument("--quiet", action="store_true", help="no progress lines")

    d = sub.add_parser("check-determinism",
                       help="run twice on the virtual clock; exit 1 if reports or traces differ")
    add_config(d)
    d.add_argument("--cycles", type=int, default=200, help="cycles of the fastest task per run")
    d.add_argument("--scenario", help="simulation scenario (default: the project's)")
    d.add_argument("--runs", type=int, default=2, help="number of runs compared (>= 2)")

    e = sub.add_parser("estimate", help="run the pose estimator offline on a recording")
    add_config(e)
    e.add_argument("--input", required=True, metavar="READINGS.csv")
    e.add_argument("--output", required=True, metavar="POSES.csv")
    e.add_argument("--block", help="estimator block of the project (default: the first)")
    e.add_argument("--calibration", metavar="CAL.yaml",
                   help="apply this Hall calibration (plc calibrate) to the readings")

    s = sub.add_parser("sim", help="run a simulated device alone, as its own process")
    ssub = s.add_subparsers(dest="device", required=True, metavar="DEVICE")
    sa = ssub.add_parser("adc", help="the simulated Modbus analog-input module")
    add_config(sa)
    sa.add_argument("--host", default="127.0.0.1")
    sa.add_argument("--port", type=int)
    sa.add_argument("--scenario", default="static")
    sa.add_argument("--duration", type=float, help="stop after S seconds")
    sd = ssub.add_parser("drives", help="the simulated CiA 402 winch drives")
    add_config(sd)
    sd.add_argument("--bus", choices=("canopen", "modbus"), default="canopen")
    sd.add_argument("--interface", help="python-can interface (default: from the YAML)")
    sd.add_argument("--channel", help="CAN channel (default: from the YAML)")
    sd.add_argument("--host", default="127.0.0.1", help="Modbus host (--bus modbus)")
    sd.add_argument("--port", type=int, help="Modbus port (--bus modbus)")
    sd.add_argument("--duration", type=float, help="stop after S seconds")
    sc = ssub.add_parser("canopen", help="every node of the project's CANopen device "
                                         "(CiA 402 drives, CiA 401 I/O modules)")
    add_config(sc)
    sc.add_argument("--device", dest="device_name", help="canopen device (default: the first)")
    sc.add_argument("--interface", help="python-can interface (default: from the YAML)")
    sc.add_argument("--channel", help="CAN channel (default: from the YAML)")
    sc.add_argument("--duration", type=float, help="stop after S seconds")
    sm = ssub.add_parser("coupler", help="a Modbus TCP I/O coupler serving a modbus device")
    add_config(sm)
    sm.add_argument("--device", dest="device_name", help="modbus device (default: the first)")
    sm.add_argument("--host", default="127.0.0.1")
    sm.add_argument("--port", type=int, help="default: the device's port")
    sm.add_argument("--duration", type=float, help="stop after S seconds")

    b = sub.add_parser("bench", help="timing benchmarks (medians and p99)")
    b.add_argument("--json", metavar="FILE", help="write the results as JSON")
    b.add_argument("--quick", action="store_true", help="fewer repetitions")
    b.add_argument("--only", action="append", default=[], metavar="NAME",
                   help="run only these benchmark groups")

    rt = sub.add_parser("retain", help="show or clear the retained values of a project")
    rsub = rt.add_subparsers(dest="action", required=True, metavar="ACTION")
    add_config(rsub.add_parser("show", help="both slots and the newest values"))
    add_config(rsub.add_parser("clear", help="remove the retain file (initial values next run)"))

    ou = sub.add_parser("opcua-user", help="manage the OPC UA users file (hashed passwords)")
    ousub = ou.add_subparsers(dest="action", required=True, metavar="ACTION")
    oa = ousub.add_parser("add", help="add a user or change a password")
    oa.add_argument("users_file", metavar="USERS_FILE")
    oa.add_argument("name", metavar="NAME")
    oa.add_argument("--password-stdin", action="store_true",
                    help="read the password from the first line of standard input")

    st = sub.add_parser("st", help="Structured Text: show generated Python, check files")
    stsub = st.add_subparsers(dest="st_command", required=True, metavar="ACTION")
    sts = stsub.add_parser("show", help="print the Python generated from FILE.st[:POU]")
    sts.add_argument("target", metavar="FILE.st[:POU]")
    sts.add_argument("--with", dest="with_files", action="append", default=[],
                     metavar="FILE.st", help="other ST files the POU uses")
    stc = stsub.add_parser("check", help="compile ST files; exit 2 with FILE:LINE:COL errors")
    stc.add_argument("files", nargs="+", metavar="FILE.st")
    stv = stsub.add_parser("survey", help="share of an ST library's POUs that compile")
    stv.add_argument("root", metavar="DIR", help="folder of .st or TwinCAT .TcPOU files")
    stv.add_argument("--json", metavar="FILE", help="write the result as JSON")

    fo = sub.add_parser("force", help="force, release or list forced variables of a "
                                      "running PLC (through its HMI)")
    fo.add_argument("name", nargs="?", metavar="NAME", help="process-image variable")
    fo.add_argument("value", nargs="?", metavar="VALUE",
                    help="1.5, 42, true, [1, 2, 3] or text (checked as a write)")
    fo.add_argument("--release", metavar="NAME", help="release one forced variable")
    fo.add_argument("--release-all", action="store_true", help="release every force")
    fo.add_argument("--list", action="store_true", help="list the active forces")
    fo.add_argument("--url", metavar="URL",
                    help="the running PLC's HMI (default http://127.0.0.1:8080/)")
    fo.add_argument("--token", help="the HMI's write token (else $PLC_HMI_TOKEN)")

    bl = sub.add_parser("baseline", help="capture the Hall baseline without the magnet")
    add_config(bl)
    bl.add_argument("--output", required=True, metavar="FILE.yaml")
    bl.add_argument("--samples", type=int, default=100)

    ca = sub.add_parser("calibrate", help="self-calibration of the Hall array with the robot")
    add_config(ca)
    ca.add_argument("--output", required=True, metavar="CAL.yaml")
    ca.add_argument("--input", metavar="CAL.csv",
                    help="fit this recording offline (else run the pattern on the machine)")
    ca.add_argument("--plot", metavar="FILE.png", help="draw the fitted gains and residuals")
    ca.add_argument("--record", metavar="CAL.csv", help="live: also save the samples")
    ca.add_argument("--scale", choices=("fixed-moment", "mean-gain"), default="fixed-moment",
                    help="fix the moment to the configured Br (default) or the mean gain to 1")
    ca.add_argument("--scenario", help="simulated machine: the magnet (default resting)")
    ca.add_argument("--half-width", type=float, default=20.0, metavar="MM",
                    help="half side of the square pattern (default 20 mm)")
    ca.add_argument("--points", type=int, default=6, help="positions per side (default 6)")
    ca.add_argument("--dwell", type=float, default=0.8, metavar="S",
                    help="averaging time per position (default 0.8 s)")
    ca.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``plc`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    # Every command ends on SIGTERM/SIGHUP as on Ctrl-C: through its finally blocks, so
    # a PLC it started takes its safe state. `plc run` handles them itself (report).
    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGTERM,
                                                                     signal.SIGHUP)}
    try:
        return _dispatch(args)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _dispatch(args: argparse.Namespace) -> int:
    # Device errors reach the user as PLC faults; the vendor libraries' own log lines
    # (pymodbus prints every timeout and frame) would only repeat them noisily.
    for name in ("pymodbus", "can", "canopen", "asyncua"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        handler = _HANDLERS[args.command]
        return int(handler(args))
    except ConfigError as err:
        for issue in err.issues:
            print(issue, file=sys.stderr)
        return EXIT_CONFIG
    except AddressInUse as err:
        print(f"plc: {err}", file=sys.stderr)
        return EXIT_CONFIG
    except PlcError as err:
        print(f"plc: error: {err}", file=sys.stderr)
        return EXIT_FAIL
    except KeyboardInterrupt:
        print("plc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_FAIL
    except Exception as err:  # a bug of ours: one line for the user, details on request
        if os.environ.get("PLC_DEBUG"):
            raise
        print(f"plc: internal error: {type(err).__name__}: {err} (set PLC_DEBUG=1 for the "
              "traceback, and please report it)", file=sys.stderr)
        return EXIT_FAIL


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def _validate(args: argparse.Namespace) -> int:
    from tools.project_loading import check_startable, load

    project = load(args.config, args.overrides)
    check_startable(project)
    n_vars, n_blocks = len(project.variables), len(project.blocks)
    print(f"{args.config}: valid ({len(project.tasks)} task(s), {len(project.devices)} "
          f"device(s), {n_blocks} block(s), {n_vars} variable(s))")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from tools.run_session import RunOptions, run_project

    options = RunOptions(
        config=args.config, overrides=args.overrides, duration_s=args.duration,
        virtual_time=args.virtual_time, scenario=args.scenario, report=args.report,
        trace=args.trace, plot=args.plot, hmi=None if args.no_hmi else args.hmi,
        hmi_token=args.hmi_token, hmi_allow_hosts=args.hmi_allow_host, opcua=args.opcua,
        quiet=args.quiet,
    )
    return run_project(options)


def _check_cycle(args: argparse.Namespace) -> int:
    from tools.check_cycle import CheckCycleOptions, check_cycle

    return check_cycle(CheckCycleOptions(
        config=args.config, overrides=args.overrides, cycles=args.cycles,
        warmup=args.warmup, repeat=args.repeat, report=args.report, junit=args.junit,
        plot=args.plot, quiet=args.quiet, loads=args.loads))


def _check_determinism(args: argparse.Namespace) -> int:
    from tools.determinism import check_determinism_command

    if args.runs < 2 or args.cycles < 1:
        print("plc: check-determinism needs --runs >= 2 and --cycles >= 1", file=sys.stderr)
        return EXIT_CONFIG
    return check_determinism_command(args.config, args.overrides, args.cycles, args.scenario,
                                     args.runs)


def _estimate(args: argparse.Namespace) -> int:
    from tools.estimate_command import estimate_command

    return int(estimate_command(args.config, args.overrides, args.input, args.output,
                                args.block, args.calibration))


def _sim(args: argparse.Namespace) -> int:
    from tools.sim_command import sim_adc, sim_canopen, sim_coupler, sim_drives

    if args.device == "adc":
        return int(sim_adc(args))
    if args.device == "canopen":
        return int(sim_canopen(args))
    if args.device == "coupler":
        return int(sim_coupler(args))
    return int(sim_drives(args))


def _bench(args: argparse.Namespace) -> int:
    from tools.bench import run_bench

    results = run_bench(quick=args.quick, only=args.only)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {args.json}")
    return EXIT_OK


def _opcua_user(args: argparse.Namespace) -> int:
    from tools.opcua_user_command import opcua_user_add

    return opcua_user_add(args.users_file, args.name, args.password_stdin)

def _st(args: argparse.Namespace) -> int:
    from tools.st_command import st_check, st_show

    if args.st_command == "survey":
        from tools.st_survey import st_survey

        return st_survey(args)
    return st_show(args) if args.st_command == "show" else st_check(args)


def _force(args: argparse.Namespace) -> int:
    from tools.force_command import ForceCommandError, force_command, options_from

    try:
        options = options_from(args.name, args.value, args.release, args.release_all,
                               args.list, args.url, args.token)
    except ForceCommandError as err:
        print(str(err), file=sys.stderr)
        return err.code
    return force_command(options)


def _baseline(args: argparse.Namespace) -> int:
    from tools.baseline_command import capture_baseline

    return int(capture_baseline(args.config, args.overrides, args.output, args.samples))


def _retain(args: argparse.Namespace) -> int:
    from tools.retain_command import retain_clear, retain_show

    if args.action == "show":
        return retain_show(args.config, args.overrides)
    return retain_clear(args.config, args.overrides)


def _calibrate(args: argparse.Namespace) -> int:
    from tools.calibrate_command import CalibrateOptions, calibrate_command

    return calibrate_command(CalibrateOptions(
        config=args.config, output=args.output, overrides=args.overrides, input=args.input,
        plot=args.plot, record=args.record, scale=args.scale, scenario=args.scenario,
        half_width_mm=args.half_width, points_per_side=args.points, dwell_s=args.dwell,
        quiet=args.quiet))


_HANDLERS: dict[str, Any] = {
    "validate": _validate, "run": _run, "check-cycle": _check_cycle,
    "check-determinism": _check_determinism, "estimate": _estimate, "sim": _sim,
    "bench": _bench, "baseline": _baseline, "calibrate": _calibrate, "retain": _retain,
    "st": _st, "opcua-user": _opcua_user, "force": _force,
}


if __name__ == "__main__":
    sys.exit(main())
