"""``plc st test PATH... [--library DIR]...``: run a project's TcUnit suites in CI.

Prints TcUnit's log lines as they come (``error: ...``, ``warning: ...``, ``hint:
...``), then one summary line with the wall time; ``--log FILE`` writes the same lines
to a file and ``--junit FILE`` a JUnit XML file. Exit 0 when every test passed, 1 when
one failed (or the run stopped: a timeout, a run-time error), 2 on a compile error
(each ``FILE:LINE:COL: message``) or a bad argument.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tools.commands.st_test_report import write_junit
from tools.commands.st_test_runner import StTestOutcome, StTestSpec, StTestState, run_st_tests


def st_test(args: argparse.Namespace) -> int:
    """Carry out ``plc st test``; the exit code."""
    if args.timeout_cycles < 1:
        print("plc st test: --timeout-cycles must be at least 1", file=sys.stderr)
        return 2
    spec = StTestSpec(list(args.paths), list(args.libraries), args.program or "",
                      args.timeout_cycles)
    outcome = run_st_tests(spec, on_line=lambda line: print(line, flush=True))
    for problem in outcome.errors:
        print(problem, file=sys.stderr)
    print(summary(outcome))
    try:
        if args.log:
            Path(args.log).write_text("".join(f"{line}\n" for line in outcome.log),
                                      encoding="utf-8")
        if args.junit:
            write_junit(outcome.report, args.junit, outcome.seconds, outcome.errors)
    except OSError as err:
        print(f"plc st test: cannot write {err.filename}: {err.strerror}", file=sys.stderr)
        return 2
    return outcome.exit_code


def summary(outcome: StTestOutcome) -> str:
    """The last line: what happened, how many tests, how long it took."""
    r = outcome.report
    if outcome.state is StTestState.COMPILE_ERROR:
        what = f"compile error ({len(outcome.errors)} problem(s))"
    elif outcome.state in (StTestState.PASSED, StTestState.FAILED):
        what = f"{r.tests} test(s) in {len(r.suites)} suite(s), {r.failed} failed"
    else:
        what = outcome.state.value
    cycles = f", {outcome.cycles} cycle(s) of {outcome.program}" if outcome.program else ""
    return f"plc st test: {what}{cycles}; {outcome.seconds:.2f} s"
