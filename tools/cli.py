"""The ``plc`` command line: validate, run, check-cycle, estimate, sim, bench, st, baseline."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from runtime.errors import ConfigError, PlcError

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_CONFIG = 2
EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="plc", description="A soft PLC for the magnetic capsule tracking robot.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add_config(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("config", help="project YAML file")
        sp.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY.PATH=VALUE", help="override a value of the project")

    v = sub.add_parser("validate", help="check a project; exit 2 with FILE:LINE:COL errors")
    add_config(v)

    r = sub.add_parser("run", help="run a project (simulated machine unless told otherwise)")
    add_config(r)
    r.add_argument("--duration", type=float, metavar="S", help="run for S seconds of PLC time")
    r.add_argument("--virtual-time", action="store_true",
                   help="run on the virtual clock, as fast as the work allows")
    r.add_argument("--scenario", help="helical, rotation, jig, intestine or static")
    r.add_argument("--report", metavar="FILE.json", help="write the run report")
    r.add_argument("--trace", metavar="FILE.csv", help="write a Scope-like trace CSV")
    r.add_argument("--plot", metavar="FILE.png", help="draw the paths of the run")
    r.add_argument("--hmi", default="127.0.0.1:8080", metavar="HOST:PORT",
                   help="serve the web HMI here (default 127.0.0.1:8080)")
    r.add_argument("--no-hmi", action="store_true", help="do not start the web HMI")
    r.add_argument("--hmi-token", help="bearer token for HMI writes (else $PLC_HMI_TOKEN)")
    r.add_argument("--quiet", action="store_true", help="no live status line")

    c = sub.add_parser("check-cycle", help="real-time compliance against the YAML budgets")
    add_config(c)
    c.add_argument("--cycles", type=int, default=1000, help="cycles of the fastest task")
    c.add_argument("--report", metavar="FILE.json")

    e = sub.add_parser("estimate", help="run the pose estimator offline on a recording")
    add_config(e)
    e.add_argument("--input", required=True, metavar="READINGS.csv")
    e.add_argument("--output", required=True, metavar="POSES.csv")
    e.add_argument("--block", help="estimator block of the project (default: the first)")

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

    b = sub.add_parser("bench", help="timing benchmarks (medians and p99)")
    b.add_argument("--json", metavar="FILE", help="write the results as JSON")
    b.add_argument("--quick", action="store_true", help="fewer repetitions")
    b.add_argument("--only", action="append", default=[], metavar="NAME",
                   help="run only these benchmark groups")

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

    bl = sub.add_parser("baseline", help="capture the Hall baseline without the magnet")
    add_config(bl)
    bl.add_argument("--output", required=True, metavar="FILE.yaml")
    bl.add_argument("--samples", type=int, default=100)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``plc`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    # Device errors reach the user as PLC faults; the vendor libraries' own log lines
    # (pymodbus prints every timeout and frame) would only repeat them noisily.
    for name in ("pymodbus", "can", "canopen"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        handler = _HANDLERS[args.command]
        return int(handler(args))
    except ConfigError as err:
        for issue in err.issues:
            print(issue, file=sys.stderr)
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


def _validate(args: argparse.Namespace) -> int:
    from tools.project_loading import load

    project = load(args.config, args.overrides)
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
        hmi_token=args.hmi_token, quiet=args.quiet,
    )
    return run_project(options)


def _check_cycle(args: argparse.Namespace) -> int:
    from tools.check_cycle import check_cycle

    return check_cycle(args.config, args.overrides, args.cycles, args.report)


def _estimate(args: argparse.Namespace) -> int:
    from tools.estimate_command import estimate_command

    return int(estimate_command(args.config, args.overrides, args.input, args.output,
                                args.block))


def _sim(args: argparse.Namespace) -> int:
    from tools.sim_command import sim_adc, sim_drives

    if args.device == "adc":
        return int(sim_adc(args))
    return int(sim_drives(args))


def _bench(args: argparse.Namespace) -> int:
    from tools.bench import run_bench

    results = run_bench(quick=args.quick, only=args.only)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {args.json}")
    return EXIT_OK


def _st(args: argparse.Namespace) -> int:
    from tools.st_command import st_check, st_show

    if args.st_command == "survey":
        from tools.st_survey import st_survey

        return st_survey(args)
    return st_show(args) if args.st_command == "show" else st_check(args)


def _baseline(args: argparse.Namespace) -> int:
    from tools.baseline_command import capture_baseline

    return int(capture_baseline(args.config, args.overrides, args.output, args.samples))


_HANDLERS: dict[str, Any] = {
    "validate": _validate, "run": _run, "check-cycle": _check_cycle, "st": _st,
    "estimate": _estimate, "sim": _sim, "bench": _bench, "baseline": _baseline,
}


def progress_line(text: str, final: bool = False) -> None:
    """A live status line on a terminal (one line per call otherwise)."""
    if sys.stderr.isatty():
        sys.stderr.write("\r\x1b[2K" + text + ("\n" if final else ""))
    else:
        sys.stderr.write(text + "\n")
    sys.stderr.flush()


def elapsed(t0: float) -> float:
    """Real seconds since ``t0`` (time.perf_counter)."""
    return time.perf_counter() - t0


if __name__ == "__main__":
    raise SystemExit(main())
