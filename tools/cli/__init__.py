"""The ``plc`` command line: one module per command, each registering its parser and
its handler (``run(args) -> exit code``); this module parses, dispatches and turns
every error into one line and an exit code (:mod:`tools.commands.console`)."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType

from runtime.errors import AddressInUse, ConfigError, PlcError
from tools.cli import (
    baseline,
    bench,
    calibrate,
    check_cycle,
    check_determinism,
    estimate,
    force,
    online_change,
    opcua_user,
    retain,
    run,
    sim,
    st,
    validate,
    watch,
)
from tools.commands.console import EXIT_CONFIG, EXIT_FAIL, EXIT_INTERRUPTED

#: The commands in the order ``plc --help`` lists them.
COMMANDS = (validate, run, check_cycle, check_determinism, estimate, sim, bench, retain,
            opcua_user, st, baseline, calibrate, force, watch, online_change)


def parser() -> argparse.ArgumentParser:
    """The parser of ``plc`` and every command."""
    p = argparse.ArgumentParser(
        prog="plc", description="A soft PLC (IEC 61131-3 style) configured in YAML: CANopen "
                                "and Modbus devices, function blocks, tasks, web HMI.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``plc`` command; returns the exit code."""
    args = parser().parse_args(argv)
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
        return int(args.handler(args))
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
