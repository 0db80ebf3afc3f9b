"""pytest plugin of capsule-plc: run your PLC project in your own tests.

Installed with the package, it is registered through the ``pytest11`` entry point
(``[project.entry-points.pytest11]`` in pyproject.toml), so a user's test file needs
no import of it. Without the installed package, load it with ``-p tools.pytest_plugin``.

Fixtures
--------
``plc_load(config, overrides=())``
    Load and validate a project (``FILE:LINE:COL`` errors fail the test).
``plc_run(config, cycles=100, *, virtual=None, simulate=None, overrides=(),
record=(), scenario=None)``
    Run a project for ``cycles`` cycles of its fastest task and return a
    :class:`tools.compliance.plc_result.PlcResult`: ``report``, ``state``, ``faults``,
    ``stats(task)``, ``value(name, cycle)`` and ``assert_budgets``,
    ``assert_state``, ``assert_no_faults``, ``assert_fault``, ``assert_value``.

``plc_st_test(paths, libraries=(), program="", timeout_cycles=100000)``
    Compile ST sources with their libraries and run their TcUnit suites on the
    virtual clock, as ``plc st test`` does; returns a
    :class:`tools.commands.st_test_runner.StTestOutcome`: ``state``, ``report``
    (suites, tests, failed), ``log``, ``failures()`` and ``assert_passed()``.

Marker
------
``@pytest.mark.plc_realtime``
    The test needs real-time scheduling (SCHED_FIFO); it is skipped, with the
    reason, where the machine does not grant it (a container without
    ``CAP_SYS_NICE``, a CI runner as an ordinary user).

Command-line options
--------------------
``--plc-set KEY.PATH=VALUE``
    Added to every ``plc_run`` and ``plc_load`` (e.g. a real device's address).
``--plc-clock {virtual,real}``
    Default clock of ``plc_run`` (default virtual: reproducible, fast).
``--plc-devices {simulated,real}``
    ``simulated`` (default) starts the project's simulated devices (its
    ``simulation:`` or ``device_simulation:`` section, :mod:`tools.simulation.project_simulation`);
    ``real`` runs against the devices of the YAML and ``--plc-set``
    (``devices.adc.host=...``).
``--plc-skip-realtime``
    Skip every ``plc_realtime`` test (a shared machine whose timing would flake).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

import pytest

from tools.compliance.plc_result import PlcResult
from tools.compliance.project_run import RunSpec, run_spec

REALTIME_MARKER = "plc_realtime"


def pytest_addoption(parser: pytest.Parser) -> None:
    """The plugin's command-line options and ini values."""
    group = parser.getgroup("capsule-plc", "capsule-plc projects in tests")
    group.addoption("--plc-set", dest="plc_set", action="append", default=[],
                    metavar="KEY.PATH=VALUE",
                    help="override a value of every project run by plc_run / plc_load")
    group.addoption("--plc-clock", dest="plc_clock", choices=("virtual", "real"),
                    default="virtual", help="default clock of plc_run (default virtual)")
    group.addoption("--plc-devices", dest="plc_devices", choices=("simulated", "real"),
                    default="simulated",
                    help="simulated devices (default) or the devices the YAML names")
    group.addoption("--plc-skip-realtime", dest="plc_skip_realtime", action="store_true",
                    help="skip every plc_realtime test (a shared machine whose timing "
                    "would make them flaky)")


def pytest_configure(config: pytest.Config) -> None:
    """Register the marker."""
    config.addinivalue_line(
        "markers", f"{REALTIME_MARKER}: needs real-time scheduling (SCHED_FIFO); skipped "
        "where the machine does not grant it")


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Skip ``plc_realtime`` tests where SCHED_FIFO is not granted."""
    if item.get_closest_marker(REALTIME_MARKER) is None:
        return
    if item.config.option.plc_skip_realtime:
        pytest.skip("real-time tests are off in this run (--plc-skip-realtime)")
    ok, why = realtime_available()
    if not ok:
        pytest.skip(f"real-time scheduling not available: {why}")


@functools.cache
def realtime_available() -> tuple[bool, str]:
    """Whether this machine grants SCHED_FIFO to a process of this user, and why not.

    Probed in a child process, so that this one keeps its scheduling policy.
    """
    if not hasattr(os, "SCHED_FIFO"):
        return False, "this OS has no SCHED_FIFO"
    code = ("import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1)); "
            "print('ok')")
    try:
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired) as err:
        return False, f"probe failed: {err}"
    if res.returncode == 0 and res.stdout.strip() == "ok":
        return True, "SCHED_FIFO granted"
    last = (res.stderr.strip().splitlines() or ["no message"])[-1]
    return False, f"SCHED_FIFO refused ({last})"


PlcRun = Callable[..., PlcResult]


@pytest.fixture
def plc_run(request: pytest.FixtureRequest) -> PlcRun:
    """Run a project and return a :class:`~tools.compliance.plc_result.PlcResult`.

    Call it as ``plc_run(config, cycles=100, virtual=None, simulate=None,
    overrides=(), record=(), scenario=None)``; ``virtual`` and ``simulate`` default
    to ``--plc-clock`` and ``--plc-devices``; ``--plc-set`` overrides come first,
    the test's ``overrides`` after them (the test's win).
    """
    opts = request.config.option

    def run(config: str | os.PathLike[str], cycles: int = 100, *,
            virtual: bool | None = None, simulate: bool | None = None,
            overrides: Sequence[str] = (), record: Sequence[str] = (),
            scenario: str | None = None) -> PlcResult:
        spec = RunSpec(
            config=os.fspath(config),
            overrides=(*opts.plc_set, *overrides),
            cycles=cycles,
            virtual=(opts.plc_clock == "virtual") if virtual is None else virtual,
            simulate=(opts.plc_devices == "simulated") if simulate is None else simulate,
            scenario=scenario,
            record=tuple(record),
        )
        return PlcResult(spec, _run(spec))

    return run


def _run(spec: RunSpec) -> Any:
    from runtime.errors import ConfigError

    try:
        return run_spec(spec)
    except ConfigError as err:
        pytest.fail("project errors:\n" + "\n".join(err.issues), pytrace=False)


@pytest.fixture
def plc_load(request: pytest.FixtureRequest) -> Callable[..., Any]:
    """Load and validate a project: ``plc_load(config, overrides=())`` -> Project."""
    opts = request.config.option

    def load_project(config: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Any:
        from runtime.errors import ConfigError
        from tools.run.project_loading import load

        try:
            return load(os.fspath(config), [*opts.plc_set, *overrides])
        except ConfigError as err:
            pytest.fail("project errors:\n" + "\n".join(err.issues), pytrace=False)

    return load_project


@pytest.fixture
def plc_st_test() -> Callable[..., Any]:
    """Run ST test suites: ``plc_st_test(paths, libraries=(), program="",
    timeout_cycles=100000)`` -> :class:`~tools.commands.st_test_runner.StTestOutcome`
    (call its ``assert_passed()``)."""
    from tools.commands.st_test_runner import StTestSpec, run_st_tests

    def run(paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
            libraries: Sequence[str | os.PathLike[str]] = (), program: str = "",
            timeout_cycles: int = 100_000) -> Any:
        given = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
        return run_st_tests(StTestSpec([os.fspath(p) for p in given],
                                       [os.fspath(p) for p in libraries], program,
                                       timeout_cycles))

    return run
