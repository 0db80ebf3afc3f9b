"""Turn a validated :class:`~io_config.project.Project` into a runnable PLC."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from function_blocks.motion.axis_block import AxisBlock
from function_blocks.motion.axis_cycle import AxisCycle
from io_config.project import Project
from io_config.project_schema import PLC, REALTIME, TASK
from io_config.section_settings import RetainSettings, TraceSettings, setting
from runtime.binding import BlockCall, PortBinding
from runtime.clock import Clock, RealClock, VirtualClock
from runtime.drivers.base import Driver
from runtime.drivers.cia402.roles import DriveVariables
from runtime.errors import ConfigError, PlcError
from runtime.fault_sink import FaultSink
from runtime.faults import Fault, Severity
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import HomingMethod
from runtime.motion.axis_status import STATUS_PORTS, status_variable_name
from runtime.plc import Plc, PlcSettings
from runtime.process_image import ProcessImage
from runtime.realtime import RealtimeSettings
from runtime.retain import RetainStore, items_for
from runtime.task import Task, TaskBudgets, TaskConfig, WatchdogReaction
from runtime.trace import TraceRecorder, recorder_for_variables


def plc_settings(project: Project) -> PlcSettings:
    """The ``plc:`` section as :class:`PlcSettings`."""
    s = project.section("plc")
    rt = s.get("realtime", {})

    def plc(key: str) -> Any:
        return setting(s, PLC, key)

    def realtime(key: str) -> Any:
        return setting(rt, REALTIME, key)

    return PlcSettings(
        base_tick_s=float(plc("base_tick_ms")) * 1e-3,
        watchdog_reaction=WatchdogReaction(plc("watchdog_reaction")),
        autostart=bool(plc("autostart")),
        snapshot_interval_s=float(plc("snapshot_interval_ms")) * 1e-3,
        realtime=RealtimeSettings(
            sched_fifo=bool(realtime("sched_fifo")),
            priority=int(realtime("priority")),
            lock_memory=bool(realtime("lock_memory")),
            gc_freeze=bool(realtime("gc_freeze")),
            switch_interval_ms=float(realtime("switch_interval_ms")),
        ),
    )


def make_clock(project: Project, virtual: bool) -> Clock:
    """A virtual clock, or the real clock with the project's spin time."""
    if virtual:
        return VirtualClock()
    rt = project.section("plc").get("realtime", {})
    return RealClock(spin_s=float(setting(rt, REALTIME, "spin_us")) * 1e-6)


def build_plc(project: Project, clock: Clock | None = None,
              device_settings: Mapping[str, Mapping[str, Any]] | None = None) -> Plc:
    """Create the process image, drivers, blocks and tasks of a project.

    No device is opened here; :meth:`Plc.open` (or :meth:`Plc.run`) does that. The
    project is not changed: each PLC gets its own copies of the variables.

    Parameters
    ----------
    project
        The validated project.
    clock
        Real (default) or virtual clock.
    device_settings
        Per device, settings that replace the project's for this PLC (a simulator's
        OS-assigned port, relaxed timeouts on the virtual clock).

    Raises
    ------
    ConfigError
        When a driver or a block refuses its settings at construction.
    """
    image = ProcessImage()
    for var in project.variables.values():
        image.add(copy.deepcopy(var))
    # One sink, made first: every driver, task and block reports into it from birth.
    sink = FaultSink()
    drivers: dict[str, Driver] = {}
    changed = device_settings or {}
    for name, dev in project.devices.items():
        settings = {**dev.settings, **changed.get(name, {})}
        try:
            drivers[name] = dev.driver(name, settings, image, sink.report)
        except (PlcError, ValueError, TypeError, KeyError) as err:
            loc = project.diagnostics.locate(dev.path)
            raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: devices.{name}: "
                               f"cannot create the driver: {err}"]) from err
    axes = {name: McAxis(name, DriveVariables.resolve(image, a.device, a.drive), a.config)
            for name, a in project.axes.items()}
    for name, a in project.axes.items():
        # The axis reacts to its drive's own faults (ErrorStop), not the whole PLC.
        drivers[a.device].hand_drive_faults_to_axis(a.drive, name)
        if a.config.homing is HomingMethod.DRIVE:
            drivers[a.device].configure_drive_homing(
                a.drive, a.config.drive_homing.setup(a.config.counts_per_unit))
    tasks: list[Task] = []
    for tname, spec in project.tasks.items():
        s = spec.settings
        b = s.get("budgets", {})
        interval_ms = float(setting(s, TASK, "interval_ms"))
        config = TaskConfig(
            name=tname,
            interval_s=interval_ms * 1e-3,
            priority=int(setting(s, TASK, "priority")),
            # No watchdog time: one interval.
            watchdog_s=float(s.get("watchdog_ms", interval_ms)) * 1e-3,
            watchdog_sensitivity=int(setting(s, TASK, "watchdog_sensitivity")),
            budgets=TaskBudgets(
                exec_p99_ms=b.get("exec_p99_ms"), exec_max_ms=b.get("exec_max_ms"),
                lateness_p99_ms=b.get("lateness_p99_ms"),
                lateness_max_ms=b.get("lateness_max_ms"), overruns=b.get("overruns"),
                exec_p50_ms=b.get("exec_p50_ms"), jitter_p99_ms=b.get("jitter_p99_ms"),
                watchdog_trips=b.get("watchdog_trips"),
            ),
        )
        calls = [_block_call(project, image, bname) for bname in spec.blocks]
        for call in calls:
            if isinstance(call.block, AxisBlock) and call.block.Axis in axes:
                call.block.bind_axis(axes[call.block.Axis])
        # The axes first, as an NC task before the PLC task: the blocks see them as
        # they are in this cycle.
        calls = [_axis_call(axes[name], image) for name, a in project.axes.items()
                 if a.task == tname] + calls
        task_drivers = [drivers[d] for d in spec.devices]
        task = Task(config, task_drivers, calls, sink.report)
        # Motion blocks inside Structured Text find their axis by name at each call.
        task.ctx.axes = {name: axes[name] for name, a in project.axes.items()
                         if a.task == tname}
        tasks.append(task)
    clock = clock or RealClock()
    return Plc(image, tasks, list(drivers.values()), plc_settings(project), clock,
               faults=sink, retain=retain_store(project, image, tasks, clock.is_virtual))


def retain_store(project: Project, image: ProcessImage, tasks: list[Task],
                 virtual: bool = False) -> RetainStore | None:
    """The project's retained variables and parameters, or None when it retains none.

    On the virtual clock a run is an experiment that must be reproducible: retain is
    used there only when ``plc.retain.virtual_clock`` is set.
    """
    settings = RetainSettings.from_project(project)
    variables = [v.name for v in image if v.retain]
    params = list(settings.parameters)
    if (not variables and not params) or (virtual and not settings.virtual_clock):
        return None
    blocks = {c.block.name: c.block for t in tasks for c in t.calls}
    return RetainStore(settings.file, items_for(image, blocks, variables, params),
                       settings.interval_s,
                       str(project.section("project").get("name", project.path.stem)))


def _axis_call(axis: McAxis, image: ProcessImage) -> BlockCall:
    """The block call that runs ``axis``'s cycle (named ``axis.<name>`` in the stats),
    its outputs wired to the axis's status variables."""
    block = AxisCycle(f"axis.{axis.name}")
    block.bind_axis(axis)
    outputs = [PortBinding(port, (image[status_variable_name(axis.name, port)],), None,
                           False) for port in STATUS_PORTS]
    return BlockCall(block, [], outputs)


def _block_call(project: Project, image: ProcessImage, name: str) -> BlockCall:
    spec = project.blocks[name]
    block = spec.cls(name, spec.params, spec.shapes)
    inputs = [
        PortBinding(port, tuple(image[n] for n in wire.names), wire.constant, wire.gather,
                    wire.negate)
        for port, wire in spec.inputs.items()
    ]
    outputs = [
        PortBinding(port, tuple(image[n] for n in wire.names), None, wire.gather)
        for port, wire in spec.outputs.items()
    ]
    return BlockCall(block, inputs, outputs)


def attach_trace(plc: Plc, project: Project, path: str | Path | None) -> TraceRecorder | None:
    """Record the project's ``trace:`` variables every N cycles to ``path``.

    ``path`` overrides the project's ``trace.path``; without either, no trace. A file
    that cannot be written is a WARNING fault ``trace_write_failed`` (the run goes on).
    """
    trace = TraceSettings.from_project(project)
    target = path or trace.path
    if not target:
        return None
    names = trace.variables or [v.name for v in plc.image]
    variables = [plc.image[n] for n in names]

    def failed(message: str) -> None:
        # From the trace's writer thread: the sink is thread-safe.
        plc.report(Fault("trace", "trace_write_failed", message, Severity.WARNING))

    recorder = recorder_for_variables(target, variables, on_failure=failed)
    every = trace.every_cycles
    task_name = trace.task or (plc.tasks[0].name if plc.tasks else "")
    task = next(t for t in plc.tasks if t.name == task_name)

    def observe(t: Task, now_s: float) -> None:
        if t.cycles % every == 0:
            recorder.sample(now_s, t.cycles)

    task.cycle_observers.append(observe)
    plc.end_hooks.append(recorder.close)
    return recorder


def retain_file(project: Project) -> Path:
    """The project's retain file name (``~`` expanded, relative to the project file)."""
    return RetainSettings.from_project(project).file
