"""Online change of a running ``plc run``: load, check, diff, prepare, switch, audit.

:class:`OnlineChangeService` is the PLC's :class:`~runtime.online_swap.OnlineChanger`:
the HMI's request thread (``POST /api/online-change``, ``plc online-change``) calls
:meth:`OnlineChangeService.change`, which, off the cycle thread:

1. reads the project file again (the running project's, or another YAML file in its
   folder), with the same ``--set`` overrides, and reloads the Python modules of
   project-defined blocks whose source changed; ST sources are compiled again when
   they changed; every check of ``plc validate`` runs. On the real clock that load
   runs in a child process (:mod:`tools.run.online_change_child`), which sends back
   the compiled ST modules and the loaded project; this process only executes those
   modules and unpickles the project (:mod:`tools.run.project_transfer`);
2. diffs it against the running project (:mod:`io_config.change_set`) and refuses
   what cannot change online, before anything changes;
3. prepares the new program (:mod:`io_config.online_preparation`) and, unless a dry
   run, hands it to the cycle thread, which switches at the next cycle boundary
   (:mod:`runtime.online_swap`), and waits for the switch;
4. logs the change (a WARNING line of this module's logger: who, when, what, the
   files' hashes) and keeps it for ``/api/status`` and the run report.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import inspect
import logging
import marshal
import os
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from enum import Enum
from pathlib import Path
from types import ModuleType
from typing import Any

from io_config.change_set import ChangeSet, diff_projects
from io_config.online_preparation import Preparation, prepare_swap
from io_config.project import Project
from io_config.structured_text.prebuilt import (
    LibraryKey,
    Outcome,
    PrebuiltLibrary,
    from_wire,
    install,
)
from runtime.errors import ConfigError, StateError
from runtime.plc import Plc
from tools.run.project_transfer import load_project_dump

_log = logging.getLogger(__name__)

SWITCH_TIMEOUT_S = 5.0
"""Longest wait for the cycle thread to reach a boundary and switch (s)."""
COMPILE_TIMEOUT_S = 120.0
"""Longest wait for the ST files to be compiled in a process of their own (s)."""
MAX_HISTORY = 100
"""Change records kept in memory (every one is logged)."""


class ChangeOutcome(Enum):
    """How an online change request ended."""

    APPLIED = "applied"
    DRY_RUN = "dry_run"
    UNCHANGED = "unchanged"
    """Nothing differs: nothing to switch."""
    REFUSED = "refused"
    """Something that needs a restart; the PLC is untouched."""
    INVALID = "invalid"
    """The changed project does not load or check; the PLC is untouched."""
    FAILED = "failed"
    """The switch did not happen (the cycle is not running)."""


class OnlineChangeService:
    """Online changes of one running PLC built from ``project``.

    Parameters
    ----------
    plc
        The running PLC (its cycle thread applies the switch).
    project
        The project it was built from.
    config
        The project file as ``plc run`` was given it.
    overrides
        The ``--set`` overrides of the run, applied to every changed project too.
    compile_elsewhere
        Load the changed project (its ST parsed and compiled) in a process of its own;
        default: on the real clock only (the virtual clock has no deadline to protect,
        and the child costs seconds).
    """

    def __init__(self, plc: Plc, project: Project, config: str,
                 overrides: list[str] | None = None,
                 compile_elsewhere: bool | None = None) -> None:
        self._plc = plc
        self._compile_elsewhere = (not plc.clock.is_virtual if compile_elsewhere is None
                                   else compile_elsewhere)
        self.project = project
        self._config = Path(config)
        self._overrides = list(overrides or [])
        self._lock = threading.Lock()
        self.history: list[dict[str, Any]] = []
        self.applied = 0
        self._module_hashes = {m.__name__: _file_hash(m.__file__)
                               for m in _block_modules(project) if m.__file__}

    def install(self) -> None:
        """Make this the PLC's online changer."""
        self._plc.online_changer = self

    def status(self) -> dict[str, Any]:
        """``{"count": changes applied, "last": the last record or None}``."""
        last = self.history[-1] if self.history else None
        return {"count": self.applied, "last": _summary(last) if last else None}

    def report(self) -> dict[str, Any]:
        """The run report's ``online_changes``: every record kept."""
        return {"applied": self.applied, "changes": list(self.history)}

    def change(self, config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
        """Load ``config`` (None: the running project's file), diff, and unless
        ``dry_run`` switch to it. Never raises for a bad project: the answer says.

        Raises
        ------
        ValueError
            ``config`` is not a YAML file in the running project's folder.
        StateError
            Another online change is in progress.
        """
        path = self._resolve(config)
        if not self._lock.acquire(blocking=False):
            raise StateError("another online change is in progress")
        try:
            return self._change(path, dry_run, by)
        finally:
            self._lock.release()

    def _resolve(self, config: str | None) -> Path:
        if config is None or not config.strip():
            return self._config
        path = Path(config)
        if not path.is_absolute():
            path = self._config.parent / path
        folder = self._config.resolve().parent
        resolved = path.resolve()
        if resolved.parent != folder or resolved.suffix not in (".yaml", ".yml") \
                or not resolved.is_file():
            raise ValueError(f"expected the running project's file or another .yaml file "
                             f"in its folder {folder}, found {config!r}")
        return path

    def _change(self, path: Path, dry_run: bool, by: str) -> dict[str, Any]:
        record: dict[str, Any] = {
            "wall_time": datetime.now(UTC).isoformat(timespec="milliseconds"),
            "by": by, "config": str(path), "dry_run": dry_run}
        # Loading, compiling and preparing is seconds of Python: on the real clock the
        # project is loaded (its ST parsed and compiled) in a process of its own; what is
        # left here runs in the cycle's idle time only (runtime.cycle_gate). The virtual
        # clock has no deadline: all of it here.
        gate = self._plc.cycle_gate
        t0, waits = time.perf_counter(), gate.waits
        timing: dict[str, Any] = {}
        child: ChildAnswer | None = None
        if self._compile_elsewhere:
            child = _compile_elsewhere(path, self._overrides)
            timing["child_s"] = round(time.perf_counter() - t0, 3)
            timing["loaded_in"] = "plc process" if child is None or (
                child.project is None and child.errors is None) else "child process"
        t1, cpu = time.perf_counter(), time.thread_time()
        with gate.background():
            prepared = self._prepare(path, record, timing, child)
        record["prepare"] = {"wall_s": round(time.perf_counter() - t0, 3),
                             "in_plc_process_s": round(time.perf_counter() - t1, 3),
                             "in_plc_process_cpu_s": round(time.thread_time() - cpu, 3),
                             "waits_for_the_cycle": gate.waits - waits,
                             "longest_unchecked_ms": round(gate.longest_stretch_s * 1e3, 3),
                             **timing}
        if isinstance(prepared, dict):
            return prepared
        new, change, prep = prepared
        record["state"] = {name: t.as_dict() for name, t in prep.state.items()}
        record["kept_instances"] = prep.kept_instances
        if prep.refusals:
            return self._finish(record, ChangeOutcome.REFUSED, errors=prep.refusals)
        if change.empty:
            return self._finish(record, ChangeOutcome.UNCHANGED)
        if dry_run:
            return self._finish(record, ChangeOutcome.DRY_RUN)
        handoff = self._plc.swaps
        handoff.offer(prep.swap)
        outcome = handoff.wait(SWITCH_TIMEOUT_S)
        if outcome is None and handoff.withdraw():
            return self._finish(record, ChangeOutcome.FAILED, errors=[
                f"the PLC's cycle did not reach a boundary within {SWITCH_TIMEOUT_S:g} s "
                f"(is it running?); nothing changed"])
        if outcome is None:  # taken just now: the switch is under way
            outcome = handoff.wait(SWITCH_TIMEOUT_S)
        assert outcome is not None
        record["switch"] = outcome.as_dict()
        self.project = new
        self.applied += 1
        return self._finish(record, ChangeOutcome.APPLIED)

    def _prepare(self, path: Path, record: dict[str, Any], timing: dict[str, Any],
                 child: ChildAnswer | None
                 ) -> tuple[Project, ChangeSet, Preparation] | dict[str, Any]:
        """Load (or take ``child``'s project), check, diff and prepare; the finished
        record when it ends there. ``timing`` gets each step's wall time (s)."""
        steps: dict[str, float] = {}
        timing["steps_s"] = steps
        clock = time.perf_counter
        try:
            t = clock()
            self._reload_changed_modules()
            steps["reload_modules"] = round(clock() - t, 4)
            t = clock()
            new = self._take_or_load(path, child, steps)
            steps["load_and_check"] = round(clock() - t, 4)
            _keep_start_stamps(self.project, new)
        except ConfigError as err:
            return self._finish(record, ChangeOutcome.INVALID, errors=list(err.issues))
        t = clock()
        record["files"] = _project_hashes(new)
        change = diff_projects(self.project, new)
        record["change"] = change.as_dict()
        steps["diff"] = round(clock() - t, 4)
        if change.restart_reasons:
            return self._finish(record, ChangeOutcome.REFUSED, errors=change.restart_reasons)
        try:
            t = clock()
            prep = prepare_swap(self._plc, self.project, new, change)
            steps["instances_and_plans"] = round(clock() - t, 4)
        except ConfigError as err:
            return self._finish(record, ChangeOutcome.INVALID, errors=list(err.issues))
        return new, change, prep

    def _take_or_load(self, path: Path, child: ChildAnswer | None,
                      steps: dict[str, float]) -> Project:
        """The child's project (its ST libraries executed here first), else this
        process's load (with the child's compiled ST libraries, when any).

        Raises
        ------
        ConfigError
            The project does not load (the child's errors, or this load's).
        """
        if child is None:
            return _load(path, self._overrides)
        if child.errors is not None:
            raise ConfigError(child.errors)
        if child.project is None:
            install(child.libraries)
            return _load(path, self._overrides)
        from io_config.structured_text.st_library import adopt

        t = time.perf_counter()
        namespaces = {}
        for key, built in child.libraries.items():
            if isinstance(built, PrebuiltLibrary):
                namespaces[built.module_name] = adopt(key, built).namespace
        steps["st_modules_executed"] = round(time.perf_counter() - t, 4)
        try:
            return load_project_dump(child.project, namespaces)
        except ValueError as err:
            # Never expected (same interpreter, same files): load it here instead.
            _log.warning("online change: the child's project did not unpickle (%s); "
                         "loading it in the PLC's process", err)
            steps["unpickle_failed"] = 1.0
            install(child.libraries)
            return _load(path, self._overrides)

    def _finish(self, record: dict[str, Any], outcome: ChangeOutcome,
                errors: list[str] | None = None) -> dict[str, Any]:
        record["outcome"] = outcome.value
        record["applied"] = outcome is ChangeOutcome.APPLIED
        record["errors"] = errors or []
        if outcome is not ChangeOutcome.DRY_RUN:
            self.history.append(record)
            del self.history[:-MAX_HISTORY]
        _log.warning("online change: %s by %s at %s from %s (%s)%s", outcome.value,
                     record["by"], record["wall_time"], record["config"],
                     ", ".join(f"{Path(f).name} {h}" for f, h in
                               record.get("files", {}).items()) or "not loaded",
                     "".join(f"; {e}" for e in record["errors"][:5])
                     or _what(record.get("change")))
        return record

    def _reload_changed_modules(self) -> None:
        """Reload the modules of project-defined Python blocks whose file changed."""
        for name, digest in list(self._module_hashes.items()):
            module = sys.modules.get(name)
            if module is None or module.__file__ is None:
                continue
            now = _file_hash(module.__file__)
            if now == digest:
                continue
            # The bytecode cache is keyed on the source's mtime in seconds and its size:
            # an edit within the same second of the same length would load stale code.
            with contextlib.suppress(OSError, ValueError):
                Path(importlib.util.cache_from_source(module.__file__)).unlink()
            try:
                importlib.reload(module)
            except Exception as err:  # a syntax error in the edited block module
                raise ConfigError([f"{module.__file__}:1:1: reloading {name} failed: "
                                   f"{type(err).__name__}: {err}"]) from err
            self._module_hashes[name] = now


@dataclass
class ChildAnswer:
    """What the online change's child process sent back.

    Attributes
    ----------
    libraries
        The ST libraries it compiled (or their errors), by files and times.
    project
        The loaded project, pickled (None: it did not load or pickle).
    errors
        The load's ``FILE:LINE:COL`` errors (None: it loaded).
    """

    libraries: dict[LibraryKey, Outcome]
    project: bytes | None
    errors: list[str] | None


def _compile_elsewhere(path: Path, overrides: list[str]) -> ChildAnswer | None:
    """Load the changed project in a process of its own
    (:mod:`tools.run.online_change_child`): it parses the ST files (blark's Earley
    parser: seconds of CPU), compiles them to Python and to code objects, runs every
    check and sends back the libraries and the loaded project; here the ST modules are
    only executed and the project unpickled. None when the child gave no answer (the
    load here then does it all)."""
    root = Path(__file__).resolve().parents[2]
    # The child imports what this process can: the project's own block modules too.
    paths = [str(root), *(p or os.getcwd() for p in sys.path)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(dict.fromkeys(paths))}
    with tempfile.TemporaryDirectory(prefix="plc-online-change-") as tmp:
        out = Path(tmp) / "answer.marshal"
        command = [sys.executable, "-m", "tools.run.online_change_child", str(path),
                   "--out", str(out), *(f"--set={o}" for o in overrides)]
        try:
            process = subprocess.Popen(command, env=env, stdin=subprocess.DEVNULL,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except OSError:
            return None
        # Lowest priority: on two cores its seconds of CPU must not delay the simulated or
        # real devices' processes the cycle waits on.
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PROCESS, process.pid, 19)
        # A blocking wait, no polling: Popen.wait(timeout) wakes up every few ms to
        # poll, and each wake-up of this normal-priority thread takes the interpreter
        # lock, which a loaded machine can then keep it from handing back to the
        # real-time cycle thread for a whole cycle (measured: 34 skipped cycles during
        # one child's 21 s). The timeout is a timer's single wait.
        timer = threading.Timer(COMPILE_TIMEOUT_S, process.kill)
        timer.name = "online-change-child-timeout"
        timer.start()
        try:
            process.wait()
        finally:
            timer.cancel()
            timer.join()
        if process.returncode != 0:
            return None
        try:
            answer = marshal.loads(out.read_bytes())
            return ChildAnswer(from_wire(answer["libraries"]), answer["project"],
                               answer["errors"])
        except (OSError, EOFError, ValueError, TypeError, KeyError):
            return None


def _load(path: Path, overrides: list[str]) -> Project:
    from tools.run.project_loading import load

    return load(str(path), overrides)


def _keep_start_stamps(old: Project, new: Project) -> None:
    """Values ``plc run`` stamps into the project at start (a calibration's age) stay
    the running project's: they are not a change."""
    for name, spec in new.blocks.items():
        before = old.blocks.get(name)
        if before is not None and "calibration_age_at_start_s" in before.params:
            spec.params.setdefault("calibration_age_at_start_s",
                                   before.params["calibration_age_at_start_s"])


def _block_modules(project: Project) -> list[ModuleType]:
    """The modules of the project's own Python blocks (not the shipped libraries)."""
    out: dict[str, ModuleType] = {}
    for spec in project.blocks.values():
        name = spec.cls.__module__
        if name.startswith(("function_blocks.", "st_generated_", "runtime.")):
            continue
        module = sys.modules.get(name)
        if module is not None:
            out[name] = module
    return list(out.values())


def _file_hash(path: str | Path | None) -> str:
    """The first 16 hex digits of a file's SHA-256 ('' when it cannot be read)."""
    if path is None:
        return ""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return ""


def _project_hashes(project: Project) -> dict[str, str]:
    """The project file's, its ST sources' and its Python block modules' hashes."""
    files = [str(project.path)]
    for spec in project.blocks.values():
        st_file = getattr(spec.cls, "st_file", "")
        if isinstance(st_file, str) and st_file and not st_file.startswith("<"):
            files.append(st_file)
        elif not spec.cls.__module__.startswith(("function_blocks.", "runtime.")):
            try:
                source = inspect.getsourcefile(spec.cls)
            except TypeError:
                source = None
            if source:
                files.append(source)
    return {f: _file_hash(f) for f in dict.fromkeys(files)}


def _what(change: dict[str, Any] | None) -> str:
    if not change:
        return ""
    b, v = change["blocks"], change["variables"]
    parts = [f"{key.replace('_', ' ')} {', '.join(b[key])}" for key in
             ("added", "removed", "code_changed", "recompiled", "wiring_changed") if b[key]]
    if b["params_changed"]:
        parts.append("parameters of " + ", ".join(b["params_changed"]))
    parts += [f"variables {key} {', '.join(v[key])}" for key in ("added", "removed",
                                                                   "retyped") if v[key]]
    if change["tasks"]:
        parts.append("task lists of " + ", ".join(change["tasks"]))
    return ": " + "; ".join(parts) if parts else ""


def _summary(record: dict[str, Any]) -> dict[str, Any]:
    """A record without its per-variable detail, for ``/api/status``."""
    return {k: record[k] for k in ("wall_time", "by", "config", "outcome", "errors",
                                   "switch", "files") if k in record}


__all__ = ["ChangeOutcome", "ChangeSet", "OnlineChangeService"]
