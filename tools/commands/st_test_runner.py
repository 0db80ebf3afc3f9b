"""Run a project's TcUnit test suites: compile, cycle the test PROGRAM, read the log.

The user's sources (files or folders) and the libraries (folders, each with its
namespace) are compiled together, afresh for every run (the parse is cached on disk,
the compile takes tenths of a second) so that no global state of a previous run is
left. The PROGRAM that calls ``TcUnit.RUN()`` (or the one named) is called once a
cycle on the virtual clock until TcUnit's log has closed its summary of results
(``| ==========TESTS FINISHED RUNNING==========`` ... ``| =====``).

TwinCAT's ``{attribute 'instance-path'}`` is emulated for a variable named
``InstancePath`` of an FB instance (TcUnit's ``FB_TestSuite`` has one): the runner
writes the instance's path, ``PROGRAM.instance``, before the first cycle (TwinCAT's
starts with the project's name, which TcUnit takes off again; the runner sets
``TwinCAT_SystemInfoVarList._AppInfo.ProjectName`` to the folder of the first source
path).
"""

from __future__ import annotations

import enum
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from blark import transform as tf

from function_blocks.st_runtime import platform_log
from io_config.structured_text.errors import StCompileError, StDiagnostics
from io_config.structured_text.st_folders import library_folder, st_files
from io_config.structured_text.st_library import StLibrary, compile_sources, read_st_file
from runtime.errors import PlcError
from runtime.function_block import CycleContext, FunctionBlock
from tools.commands.st_test_report import CaseStatus, ReportReader, TcUnitReport

_RUN_CALL = re.compile(r"\b(?:\w+\.)*RUN(?:_IN_SEQUENCE)?\s*\(", re.I)


class StTestState(enum.Enum):
    """How a run ended."""

    PASSED = "passed"
    FAILED = "failed"
    TIMED_OUT = "timed out"
    RUN_ERROR = "run-time error"
    COMPILE_ERROR = "compile error"


@dataclass
class StTestSpec:
    """What to run.

    Attributes
    ----------
    paths
        The user's ST files or folders (a TwinCAT PLC project folder included).
    libraries
        Library folders; a library's namespace is its ``.plcproj``'s
        ``DefaultNamespace``, else the folder's name.
    program
        The PROGRAM to cycle; '' for the one that calls ``RUN()``.
    timeout_cycles
        Cycles after which the run stops as timed out.
    cycle_s
        Virtual cycle time (s).
    """

    paths: list[str | Path]
    libraries: list[str | Path] = field(default_factory=list)
    program: str = ""
    timeout_cycles: int = 100_000
    cycle_s: float = 0.01


@dataclass
class StTestOutcome:
    """The result of a run: its state, TcUnit's report and log, problems, timing."""

    state: StTestState
    report: TcUnitReport
    log: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    cycles: int = 0
    seconds: float = 0.0
    program: str = ""

    def failures(self) -> list[str]:
        """The failed tests, ``suite@test: message``, and what stopped the run."""
        failed = [f"{suite.name}@{case.name}: {case.message}" for suite in self.report.suites
                  for case in suite.cases if case.status is CaseStatus.FAIL]
        return [*self.errors, *failed]

    def assert_passed(self) -> None:
        """Raise AssertionError naming the failed tests (or the compile errors, the
        timeout) unless every test passed."""
        if self.state is not StTestState.PASSED:
            raise AssertionError(f"plc st test: {self.state.value}:\n"
                                 + "\n".join(self.failures()))

    @property
    def exit_code(self) -> int:
        """0 all passed, 1 a test failed (or the run did not finish), 2 compile error."""
        if self.state is StTestState.PASSED:
            return 0
        return 2 if self.state is StTestState.COMPILE_ERROR else 1


def run_st_tests(spec: StTestSpec, on_line: Callable[[str], None] | None = None
                 ) -> StTestOutcome:
    """Compile and run; ``on_line`` receives each log line as it comes
    (``error: ...``)."""
    t0 = time.perf_counter()
    reader = ReportReader()
    log: list[str] = []
    try:
        lib, program = _compile(spec)
    except (StCompileError, PlcError, ValueError) as err:
        return StTestOutcome(StTestState.COMPILE_ERROR, reader.report,
                             errors=list(err.issues) if isinstance(err, StCompileError)
                             else [str(err)], seconds=time.perf_counter() - t0)

    def sink(msg_type: int, text: str) -> None:
        line = platform_log.format_line(msg_type, text)
        log.append(line)
        reader.line(text)
        if on_line is not None:
            on_line(line)

    state = StTestState.TIMED_OUT
    errors: list[str] = []
    cycle = 0
    with platform_log.sink_installed(sink):
        try:
            instance = lib.block(program)(program)
            set_instance_paths(instance, program)
            set_project_name(lib, project_name(spec))
            while cycle < spec.timeout_cycles and not reader.report.finished:
                instance.call(CycleContext(now_s=cycle * spec.cycle_s, dt_s=spec.cycle_s,
                                           cycle=cycle))
                cycle += 1
        except PlcError as err:  # StRuntimeError names the ST file and line
            state, errors = StTestState.RUN_ERROR, [str(err)]
    if reader.report.finished:
        state = StTestState.FAILED if reader.report.failed else StTestState.PASSED
    elif state is StTestState.TIMED_OUT:
        errors = [f"TcUnit did not report all test suites finished within "
                  f"{spec.timeout_cycles} cycles ({spec.timeout_cycles * spec.cycle_s:g} s "
                  f"of virtual time): a test that never calls TEST_FINISHED()? "
                  f"(--timeout-cycles N to wait longer)"]
    return StTestOutcome(state, reader.report, log, errors, cycle,
                         time.perf_counter() - t0, program)


def _compile(spec: StTestSpec) -> tuple[StLibrary, str]:
    """The compiled sources and the PROGRAM to cycle.

    Raises
    ------
    StCompileError
        With every problem, ``FILE:LINE:COL: message``.
    ValueError
        For a path that does not exist, or no (or several) test PROGRAMs.
    """
    diag = StDiagnostics()
    user = [f for p in spec.paths for f in st_files(p)]
    sources = [read_st_file(str(f), diag) for f in user]
    for folder in spec.libraries:
        lib_folder = library_folder(folder)
        for f in lib_folder.files:
            src = read_st_file(str(f), diag)
            src.namespace = lib_folder.namespace
            sources.append(src)
    lib = compile_sources(sources, diag)
    if spec.program:
        if spec.program.upper() not in lib.blocks:
            raise ValueError(f"no PROGRAM {spec.program!r} in the sources")
        return lib, lib.names.get(spec.program.upper(), spec.program)
    runners = [str(item.name) for src in sources[:len(user)] for item in src.items
               if isinstance(item, tf.Program) and _RUN_CALL.search(str(item.body or ""))]
    if len(runners) != 1:
        found = ", ".join(runners) if runners else "none"
        raise ValueError(f"expected one PROGRAM that calls TcUnit.RUN() in "
                         f"{', '.join(str(p) for p in spec.paths)}, found {found}: "
                         "name it with --program NAME")
    return lib, runners[0]


def project_name(spec: StTestSpec) -> str:
    """The PLC project's name: the folder of the first source path (a file's folder)."""
    first = Path(spec.paths[0]).resolve() if spec.paths else Path("PLC")
    return (first if first.is_dir() else first.parent).name or "PLC"


def set_project_name(lib: StLibrary, name: str) -> None:
    """``TwinCAT_SystemInfoVarList._AppInfo.ProjectName`` (when the sources use it):
    TcUnit takes the project's name off a suite's instance path, which TwinCAT starts
    with it, so that the suite is named ``PRG_TEST.suite`` as in TwinCAT."""
    info = getattr(lib.global_variables, "f_TWINCAT_SYSTEMINFOVARLIST", None)
    app = getattr(info, "f__APPINFO", None)
    if app is not None:
        app.f_PROJECTNAME = name[:63]


def set_instance_paths(block: FunctionBlock, path: str) -> None:
    """Give every FB instance under ``block`` that has an ``InstancePath`` variable its
    path (``PRG_TEST.fbSuite``), as TwinCAT's ``{attribute 'instance-path'}`` does."""
    seen: set[int] = set()

    def visit(obj: Any, where: str) -> None:
        if id(obj) in seen:
            return
        seen.add(id(obj))
        d = obj.__dict__
        if "_v_INSTANCEPATH" in d and isinstance(d["_v_INSTANCEPATH"], str):
            d["_v_INSTANCEPATH"] = where
        for key, value in d.items():
            if isinstance(value, FunctionBlock):
                name = value.name if key.startswith("_v_") else key
                visit(value, f"{where}.{name}")

    visit(block, path)
