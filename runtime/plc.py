"""The PLC: lifecycle, fault reaction, commands at cycle boundaries, snapshots.

States (``PlcState``): STOP (I/O runs, blocks do not, outputs at their safe values),
RUN, ERROR (the safe state: drivers quick-stopped and disabled, outputs at their safe
values, waiting for an acknowledge). Commands from other threads (HMI, Ctrl-C) are
queued and applied by the cycle thread between cycles, so nothing outside the cycle
ever touches its data in place.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from runtime.clock import Clock, RealClock
from runtime.cycle_gate import CycleGate
from runtime.drivers.base import Driver
from runtime.errors import BindingError, DriverError, PlcError, StateError
from runtime.fault_sink import FaultSink
from runtime.faults import Fault, Severity
from runtime.forcing import ForceTable
from runtime.function_block import FunctionBlock
from runtime.online_swap import OnlineChanger, SwapHandoff, SwapOutcome, apply_swap, measured
from runtime.plc_state import PlcCommand as PlcCommand  # re-exported: the PLC's API
from runtime.plc_state import PlcState as PlcState
from runtime.process_image import ProcessImage, Variable
from runtime.realtime import (
    RealtimeReport,
    RealtimeSettings,
    apply_realtime,
    collect_in_idle,
    release_realtime,
)
from runtime.retain import RetainStore
from runtime.scheduler import Scheduler
from runtime.task import Task, WatchdogReaction


@dataclass
class PlcSettings:
    """PLC-wide settings.

    Attributes
    ----------
    base_tick_s
        Base tick (s) of the scheduler.
    watchdog_reaction
        What a tripped watchdog does.
    autostart
        Go to RUN after boot.
    snapshot_interval_s
        How often the cycle thread publishes a snapshot for the HMI (s).
    realtime
        OS real-time settings for the cycle thread.
    """

    base_tick_s: float = 0.001
    watchdog_reaction: WatchdogReaction = WatchdogReaction.WARN
    autostart: bool = True
    snapshot_interval_s: float = 0.05
    realtime: RealtimeSettings = field(default_factory=RealtimeSettings)


Snapshot = tuple[float, int, dict[str, tuple[Any, int, float]]]


@dataclass(frozen=True)
class ShutdownReport:
    """How :meth:`Plc.shut_down` went.

    Attributes
    ----------
    cycles
        Task cycles run (all tasks) with safe outputs until the devices were safe.
    duration_s
        Clock time it took (s).
    safe_state_reached
        Every device reported its safe state within the bound.
    """

    cycles: int
    duration_s: float
    safe_state_reached: bool

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form for the run report."""
        return {"cycles": self.cycles, "duration_s": round(self.duration_s, 6),
                "safe_state_reached": self.safe_state_reached}


class Plc:
    """A soft PLC: process image, tasks, drivers and blocks, run on a clock.

    Parameters
    ----------
    image
        The process image.
    tasks
        Configured tasks (with their drivers and block calls).
    drivers
        All devices, in open order.
    settings
        PLC-wide settings.
    clock
        Real or virtual clock.
    faults
        The sink whose ``report`` the tasks, their blocks and the drivers were built
        with; the PLC drains it at every cycle boundary. A PLC made without one makes
        its own (for tasks and drivers that report nothing).
    retain
        Retained variables and parameters: restored before the first cycle, captured
        every interval at a cycle boundary, written by their own thread.
    """

    def __init__(
        self,
        image: ProcessImage,
        tasks: list[Task],
        drivers: list[Driver],
        settings: PlcSettings | None = None,
        clock: Clock | None = None,
        faults: FaultSink | None = None,
        retain: RetainStore | None = None,
    ) -> None:
        self.image = image
        self.tasks = tasks
        self.drivers = drivers
        self.settings = settings or PlcSettings()
        self.clock = clock or RealClock()
        self.state = PlcState.STOP
        self.faults: list[Fault] = []
        self.sink = faults if faults is not None else FaultSink()
        self.retain = retain
        self._commands: collections.deque[PlcCommand] = collections.deque()
        self._writes: collections.deque[tuple[str, Any]] = collections.deque()
        self._snapshot: Snapshot = (0.0, 0, {})
        self._last_snapshot_s = -1e9
        self._last_snapshot_wall_s = -1e9
        self._snapshot_params: list[tuple[str, FunctionBlock, str]] | None = None
        self._stop_event = threading.Event()
        self._opened = False
        self._io_threads: list[threading.Thread] = []
        self._extra_rt_threads: list[threading.Thread] = []
        self._booted = False
        self.realtime_report = RealtimeReport()
        self.scheduler = Scheduler(tasks, self.settings.base_tick_s)
        self.ticks = 0
        self.time_s = 0.0
        self.end_hooks: list[Callable[[], None]] = []
        self._snapshot_sinks: list[Callable[[Snapshot], object]] = []
        self._blocks: dict[str, FunctionBlock] = {
            c.block.name: c.block for t in tasks for c in t.calls
        }
        self._safe_outputs: list[tuple[Variable, Any]] = []
        self._stopping = False
        """In :meth:`shut_down`: output forces wait, the devices get safe values."""
        self.forces = ForceTable(image)
        """Forced variables and their audit (:mod:`runtime.forcing`); in memory only."""
        for task in tasks:
            task.forces = self.forces
        self.cycle_gate = CycleGate()
        """Where background work in this process (an online change's preparation) waits
        for the cycle's idle time (:mod:`runtime.cycle_gate`)."""
        self.swaps = SwapHandoff()
        """The one-slot handoff of a prepared online change (:mod:`runtime.online_swap`)."""
        self.online_changer: OnlineChanger | None = None
        """What loads, checks and prepares an online change from a project file (set by
        ``plc run``, which knows the project); None: no online change."""
        self.last_switch: SwapOutcome | None = None

    # -- faults -----------------------------------------------------------------

    def report(self, fault: Fault) -> None:
        """Raise a fault; thread-safe, handled at the next cycle boundary."""
        self.sink.report(fault)

    def _handle_faults(self) -> None:
        if not self.sink:
            return  # the common case, several times a tick: nothing to drain
        worst: Severity | None = None
        for fault in self.sink.drain():
            if not fault.time_s:
                fault.time_s = self.time_s
            self.faults.append(fault)
            if len(self.faults) > 1000:
                del self.faults[:100]
            if worst is None or fault.severity > worst:
                worst = fault.severity
        if worst is Severity.ERROR and self.state is not PlcState.ERROR:
            self._enter(PlcState.ERROR)

    # -- commands ---------------------------------------------------------------

    def command(self, name: str) -> None:
        """Queue an operator command by name (thread-safe).

        Raises
        ------
        ValueError
            For an unknown command.
        StateError
            When the command is not accepted in the present state.
        """
        try:
            cmd = PlcCommand(name)
        except ValueError:
            names = ", ".join(c.value for c in PlcCommand)
            raise ValueError(f"unknown command {name!r}; expected one of {names}") from None
        if cmd is PlcCommand.START and self.state is PlcState.ERROR and self.active_faults():
            raise StateError("acknowledge the faults before start")
        self._commands.append(cmd)

    def _apply_commands(self) -> None:
        while self._commands:
            cmd = self._commands.popleft()
            try:
                self._apply_command(cmd)
            except Exception as err:
                self.report(Fault("plc", "command_exception", f"command {cmd.value} raised "
                                  f"{type(err).__name__}: {err}", Severity.ERROR,
                                  self.time_s))
        while self._writes:
            name, value = self._writes.popleft()
            try:
                self._apply_write(name, value)
            except ValueError as err:
                # Checked when queued; the block's state moved on since and it refuses
                # now (it keeps its previous value): the write is lost, the PLC runs.
                self.report(Fault(name, "write_refused", f"write of {name} refused when "
                                  f"applied: {err}", Severity.WARNING, self.time_s))
            except Exception as err:
                self.report(Fault(name, "write_exception", f"applying the write of {name} "
                                  f"raised {type(err).__name__}: {err}", Severity.ERROR,
                                  self.time_s))
        self._handle_faults()

    def _apply_command(self, cmd: PlcCommand) -> None:
        if cmd is PlcCommand.START:
            if self.state is PlcState.STOP or (
                self.state is PlcState.ERROR and not self.active_faults()
            ):
                self._enter(PlcState.RUN)
        elif cmd is PlcCommand.STOP:
            if self.state is PlcState.RUN:
                self._enter(PlcState.STOP)
        elif cmd is PlcCommand.QUICK_STOP:
            self.report(Fault("operator", "quick_stop", "quick stop by the operator",
                              Severity.ERROR, self.time_s))
            self._handle_faults()
        elif cmd is PlcCommand.ACK:
            for f in self.faults:
                f.acknowledged = True
            if self.state is PlcState.ERROR:
                self._enter(PlcState.STOP)
            # After the STOP transition: its enter_safe_state must not latch the
            # drivers' safe state again right after the acknowledge released it.
            for d in self.drivers:
                d.acknowledge()
        elif cmd is PlcCommand.RESET:
            self._cold_reset()

    def active_faults(self) -> list[Fault]:
        """Faults of ERROR severity not yet acknowledged."""
        return [f for f in self.faults if f.severity is Severity.ERROR and not f.acknowledged]

    def _enter(self, state: PlcState) -> None:
        if state is not PlcState.RUN:
            for d in self.drivers:
                try:
                    d.enter_safe_state()
                except PlcError as err:
                    self.faults.append(Fault(d.name, "safe_state_failed", str(err),
                                             Severity.WARNING, self.time_s))
        self.state = state

    def _cold_reset(self) -> None:
        for task in self.tasks:
            for call in task.calls:
                call.block.reset()
        for v in self.image:
            v.reset()
        self.state = PlcState.STOP

    # -- writes from outside ----------------------------------------------------

    def write_variable(self, name: str, value: Any) -> None:
        """Check a write now and apply it at the next cycle boundary (thread-safe).

        ``name`` is a writable variable or a block parameter ``<block>.<param>``.

        Raises
        ------
        BindingError
            Unknown name.
        PermissionError
            Not writable.
        ValueError
            Wrong type or outside the declared limits.
        """
        if name in self.image:
            var = self.image[name]
            if not var.writable:
                raise PermissionError(f"{name} is not writable")
            checked = var.checked_value(value)
        else:
            block, param = self._param(name)
            checked = block.validate_param(param, value)
        self._writes.append((name, checked))

    def _param(self, name: str) -> tuple[FunctionBlock, str]:
        bname, _, pname = name.rpartition(".")
        block = self._blocks.get(bname)
        if block is None or pname not in type(block).ports_of("param"):
            raise BindingError(f"unknown variable or parameter {name!r}")
        return block, pname

    def _apply_write(self, name: str, value: Any) -> None:
        if name in self.image:
            self.image[name].set(value, timestamp_s=self.time_s)
        else:
            block, param = self._param(name)
            block.set_param(param, value)

    # -- forcing ----------------------------------------------------------------

    def force(self, name: str, value: Any, by: str) -> dict[str, Any]:
        """Force a process-image variable from the next cycle boundary on (thread-safe).

        Checked like a write (type, ``min``/``max``) but on any variable of the image;
        audited (``by``, wall and PLC time) in the log, the status and the report.

        Returns
        -------
        dict
            The force as :meth:`runtime.forcing.Force.as_dict`.

        Raises
        ------
        BindingError
            Unknown variable (block parameters are not forced: write them).
        PermissionError
            A drive's command variable without ``force: allowed``.
        ValueError
            Wrong type or outside the declared limits.
        """
        if name not in self.image:
            try:
                self._param(name)
            except BindingError:
                pass
            else:
                raise BindingError(f"{name} is a block parameter: parameters are written "
                                   f"(within their limits), not forced")
        return self.forces.force(name, value, by).as_dict()

    def release_force(self, name: str, by: str) -> None:
        """Release one forced variable at the next cycle boundary (thread-safe, audited).

        Raises
        ------
        BindingError
            Unknown variable.
        KeyError
            The variable is not forced.
        """
        self.forces.release(name, by)

    def release_all_forces(self, by: str) -> list[str]:
        """Release every forced variable (thread-safe, audited); returns their names."""
        return self.forces.release_all(by)

    def force_list(self) -> list[dict[str, Any]]:
        """The active forces (:meth:`runtime.forcing.Force.as_dict` each)."""
        return [f.as_dict() for f in self.forces.forces()]

    # -- running ----------------------------------------------------------------

    def open(self) -> None:
        """Open every driver (boot the devices); closes what opened on failure.

        Raises
        ------
        DriverError
            When a device cannot be opened; the message names it.
        """
        self._safe_outputs = [
            (v, v.initial if v.safe_value is None else v.safe_value)
            for v in self.image.in_area_output()
        ]
        opened: list[Driver] = []
        before = set(threading.enumerate())
        try:
            for d in self.drivers:
                d.open()
                opened.append(d)
        except PlcError:
            for d in reversed(opened):
                d.close()
            raise
        except Exception as err:  # a vendor error the driver did not wrap
            for d in reversed(opened):
                d.close()
            raise DriverError(f"{self.drivers[len(opened)].name}: {err}") from err
        # The threads the drivers started (bus receivers, client loops): the cycle waits
        # on them, so they are scheduled like it (runtime.realtime).
        self._io_threads = [*self._extra_rt_threads,
                            *(t for t in threading.enumerate() if t not in before)]
        self._opened = True

    def close(self) -> None:
        """Save the retained values, take the safe state, close every driver (idempotent)."""
        if self.retain is not None and self._booted:
            self.forces.restore()  # retained are the unforced values: no force survives
            self.retain.close(self.time_s)
        if self._opened:
            self._enter(PlcState.STOP if self.state is not PlcState.ERROR else self.state)
        for d in reversed(self.drivers):
            try:
                d.close()
            except Exception as err:  # never let one device stop the others closing
                self.faults.append(Fault(d.name, "close_failed", str(err), Severity.WARNING))
        self._opened = False
        for hook in self.end_hooks:
            hook()
        self.end_hooks.clear()
        release_realtime(self.realtime_report)

    def add_realtime_threads(self, threads: Iterable[threading.Thread]) -> None:
        """Schedule ``threads`` like the cycle thread from the next :meth:`run` on.

        For threads the cycle depends on that the drivers did not start themselves
        (simulated devices standing in for hardware with its own processor).
        """
        self._extra_rt_threads.extend(threads)
        if self._opened:
            self._io_threads.extend(threads)

    def request_stop(self) -> None:
        """Ask :meth:`run` to return after the current cycle (thread-safe)."""
        self._stop_event.set()

    def run(
        self,
        duration_s: float | None = None,
        progress: Callable[[Plc], None] | None = None,
        progress_interval_s: float = 1.0,
        until: Callable[[], bool] | None = None,
    ) -> None:
        """Run the cycles on the clock until ``duration_s`` or :meth:`request_stop`.

        Parameters
        ----------
        duration_s
            Clock time to run (s); None runs until stopped.
        progress
            Called about every ``progress_interval_s`` of real time.
        until
            Also end after a tick whose tasks ran when this returns True.
        """
        self._prepare_run()
        clock = self.clock
        virtual = clock.is_virtual
        sched = self.scheduler
        base = self.settings.base_tick_s
        tick = self.ticks
        # Deadlines are absolute from this run's first tick; a resumed run continues
        # the tick count (task cycle numbers and PLC time go on).
        start_s = clock.now() - sched.deadline_s(tick)
        end_s = None if duration_s is None else sched.deadline_s(tick) + duration_s - 1e-12
        next_progress = time.perf_counter() + progress_interval_s
        interval_s = self.settings.snapshot_interval_s
        perf = time.perf_counter
        gate = self.cycle_gate
        gate.enabled = not virtual
        to_perf = time.perf_counter() - clock.now()  # clock time -> perf counter time
        try:
            while not self._stop_event.is_set():
                deadline = start_s + sched.deadline_s(tick)
                if end_s is not None and sched.deadline_s(tick) >= end_s:
                    break
                if gate.enabled:
                    gate.idle_until(deadline + to_perf)
                clock.sleep_until(deadline)
                if gate.enabled:
                    gate.tick_starts()
                now = clock.now()
                lateness = 0.0 if virtual else now - deadline
                self.time_s = sched.deadline_s(tick)
                due = self._run_due_tasks(tick, lateness, virtual)
                # The snapshot is for the HMI, which reads it in real time: on the virtual
                # clock, whose cycles run faster than real time, one every interval of PLC
                # time AND of wall time is as fresh as a reader can see.
                if self.time_s - self._last_snapshot_s >= interval_s and (
                        not virtual or perf() - self._last_snapshot_wall_s >= interval_s):
                    self._publish_snapshot()
                if self.retain is not None and self.retain.due(self.time_s):
                    self._capture_retained()
                tick = sched.next_tick(tick)
                if until is not None and due and until():
                    self.ticks = tick
                    break
                if not virtual:
                    tick = sched.skip_to(tick, (clock.now() - start_s) / base)
                    if self.realtime_report.gc_frozen:
                        collect_in_idle()
                self.ticks = tick
                if progress is not None and time.perf_counter() >= next_progress:
                    next_progress = time.perf_counter() + progress_interval_s
                    progress(self)
        finally:
            gate.close()
        self._stop_event.clear()
        if virtual:
            clock.sleep_until(start_s + sched.deadline_s(tick))
        self._publish_snapshot()

    def _capture_retained(self) -> None:
        """Capture the retained values as they are without the forces (cycle thread)."""
        assert self.retain is not None
        forces = self.forces
        if not forces.active:
            self.retain.capture(self.time_s)
            return
        forces.restore()
        try:
            self.retain.capture(self.time_s)
        finally:
            forces.reapply()

    def _prepare_run(self) -> None:
        """Boot on the first run (open, retained values, autostart); OS settings."""
        booting = not self._booted
        self._booted = True
        if not self._opened:
            self.open()
        if booting and self.retain is not None:
            self.retain.restore(self.image, self._blocks, self.report)
            self.retain.start()
        release_realtime(self.realtime_report)  # a resumed run applies them afresh
        self.realtime_report = apply_realtime(self.settings.realtime, not self.clock.is_virtual,
                                              self._io_threads)
        # Autostart belongs to the boot: a resumed run keeps an operator's STOP.
        if (booting and self.settings.autostart and self.state is PlcState.STOP
                and not self.faults):
            self.state = PlcState.RUN

    def _run_due_tasks(self, tick: int, lateness_s: float, virtual: bool) -> list[Task]:
        """One base tick: faults, forces and commands at the boundary, then each due task."""
        self._handle_faults()
        forces = self.forces
        forces.plc_time_s = self.time_s
        forces.sync()
        if forces.active:
            forces.restore()  # unforced values back, under the operator's writes
        self._apply_commands()
        due = self.scheduler.due(tick)
        # At a tick where tasks run: the switch's cost is seen with their first cycle.
        switched = self._switch_program() if self.swaps.pending and due else None
        for task in due:
            logic = self.state is PlcState.RUN
            # The safe state and the stop sequence are not forced: outputs safe.
            forces.outputs_enabled = self.state is not PlcState.ERROR and not self._stopping
            if not logic:
                for v, safe in self._safe_outputs:
                    v.set(safe, timestamp_s=self.time_s)
            if task.run_cycle(self.time_s, lateness_s, virtual, logic):
                self._watchdog_tripped(task)
            self._handle_faults()
        if switched is not None:
            # The outcome waits for the first cycles of the new program: their cost is
            # the switch's too (first calls of new code).
            outcome = replace(switched, first_cycle_exec_ms={t.name: round(t.last_exec_ms, 4)
                                                             for t in due})
            self.last_switch = outcome
            self.swaps.finish(outcome)
        return due

    def _switch_program(self) -> SwapOutcome | None:
        """Apply the pending online change in one step, at this cycle boundary."""
        t0 = time.perf_counter()
        swap = self.swaps.take()
        if swap is None:
            return None
        warnings: list[str] = []
        try:
            blocks, warnings = apply_swap(swap, self.image, self.tasks, self.report,
                                          self.time_s)
            self._blocks = blocks
            self._snapshot_params = None
            if self.retain is not None:
                self.retain.rebind(self.image, blocks)
        except Exception as err:  # a bug of ours, mid-switch: the program is not whole
            warnings.append(f"switch failed: {type(err).__name__}: {err}")
            self.report(Fault("plc", "online_change_failed", warnings[-1], Severity.ERROR,
                              self.time_s))
        return SwapOutcome(measured(t0), self.time_s,
                           self.tasks[0].cycles if self.tasks else 0, tuple(warnings))

    # -- online change ------------------------------------------------------------

    def online_change(self, config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
        """Load a changed project, check it, and switch to it at a cycle boundary.

        Called off the cycle thread (the HMI's request thread); the work is the
        :attr:`online_changer`'s (:mod:`tools.run.online_change_service`).

        Returns
        -------
        dict
            The change set, and whether it was applied.

        Raises
        ------
        StateError
            This PLC has no online changer (it was not started from a project file).
        """
        changer = self.online_changer
        if changer is None:
            raise StateError("online change needs a PLC started from a project file "
                             "(plc run)")
        return changer.change(config, dry_run, by)

    def shut_down(self, timeout_s: float = 1.0) -> ShutdownReport:
        """Take the safe state and keep the I/O cycling until every device is safe.

        As TwinCAT's stop, not a pulled plug: the PLC goes to STOP (or stays in ERROR),
        outputs take their safe values, and the tasks keep latching and publishing
        (blocks not called) until every driver reports :meth:`Driver.safe_state_reached`
        (drives quick-stopped, then de-energized), at least one cycle, at most
        ``timeout_s`` of clock time. Then :meth:`close` releases the devices.
        """
        if not self._opened:
            return ShutdownReport(0, 0.0, all(d.safe_state_reached() for d in self.drivers))
        if self.state is PlcState.RUN:
            self._enter(PlcState.STOP)
        else:
            self._enter(self.state)  # ERROR or STOP: send the safe state again
        cycles0 = sum(t.cycles for t in self.tasks)
        t0 = self.scheduler.deadline_s(self.ticks)
        # The observers (trace, a scenario's scoring) record the run, not its stop, so
        # that a run of N cycles is N trace rows; the stop has its own report.
        observers = [t.cycle_observers for t in self.tasks]
        for t in self.tasks:
            t.cycle_observers = []
        self._stopping = True
        try:
            self.run(timeout_s, until=lambda: all(d.safe_state_reached() for d in self.drivers))
        finally:
            self._stopping = False
            for t, kept in zip(self.tasks, observers, strict=True):
                t.cycle_observers = kept
        return ShutdownReport(sum(t.cycles for t in self.tasks) - cycles0,
                              self.scheduler.deadline_s(self.ticks) - t0,
                              all(d.safe_state_reached() for d in self.drivers))

    def _watchdog_tripped(self, task: Task) -> None:
        reaction = self.settings.watchdog_reaction
        if self.clock.is_virtual:
            # On the virtual clock execution is still timed on the host, whose load is
            # not the PLC's: the trip is reported, but the reaction would make the run
            # depend on the host and so not reproducible. check-cycle runs in real time.
            reaction = WatchdogReaction.WARN
        severity = Severity.ERROR if reaction is WatchdogReaction.SAFE_STATE else Severity.WARNING
        self.report(Fault(task.name, "watchdog",
                          f"cycle {task.last_exec_ms:.2f} ms exceeded the watchdog "
                          f"{task.config.watchdog_s * 1e3:g} ms", severity, self.time_s,
                          task.cycles))
        if reaction is WatchdogReaction.STOP and self.state is PlcState.RUN:
            self._enter(PlcState.STOP)

    # -- views for the HMI and reports ------------------------------------------

    def add_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Call ``sink(snapshot)`` on the cycle thread each time a snapshot is published.

        A sink must be quick and must not block (e.g. one copy into shared memory); one
        that raises is reported as a WARNING fault and removed, the cycle goes on.
        """
        self._snapshot_sinks = [*self._snapshot_sinks, sink]

    def remove_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Stop calling ``sink`` (thread-safe; unknown sinks are ignored)."""
        self._snapshot_sinks = [s for s in self._snapshot_sinks if s != sink]

    def make_snapshot(self) -> Snapshot:
        """A fresh snapshot of the image and the scalar block parameters, not published."""
        values = self.image.snapshot()
        params = self._snapshot_params
        if params is None:
            params = self._snapshot_params = [
                (f"{bname}.{pname}", block, pname)
                for bname, block in self._blocks.items()
                for pname, port in type(block).ports_of("param").items()
                if port.shape == ()]
        t = self.time_s
        for key, block, pname in params:
            values[key] = (block.__dict__[pname], 0, t)
        cycles = self.tasks[0].cycles if self.tasks else 0
        return (t, cycles, values)

    def _publish_snapshot(self) -> None:
        snapshot = self._snapshot = self.make_snapshot()
        self._last_snapshot_s = snapshot[0]
        for sink in self._snapshot_sinks:
            try:
                sink(snapshot)
            except Exception as err:  # a reader's problem must not stop the machine
                self.remove_snapshot_sink(sink)
                self.report(Fault("snapshot", "sink_failed",
                                  f"snapshot sink {sink!r} removed: {err}",
                                  Severity.WARNING, self.time_s))
        self._last_snapshot_wall_s = time.perf_counter()

    def snapshot(self) -> Snapshot:
        """The latest immutable copy of the process image: (time_s, cycle, values)."""
        return self._snapshot

    def status(self) -> dict[str, Any]:
        """PLC state, faults, task and device statistics (JSON-friendly)."""
        return {
            "plc_state": self.state.value,
            "time_s": round(self.time_s, 6),
            "virtual_time": self.clock.is_virtual,
            "cycles": self.tasks[0].cycles if self.tasks else 0,
            "faults": [f.as_dict() for f in list(self.faults)[-50:]],
            "tasks": {t.name: t.stats() for t in self.tasks},
            "devices": {d.name: d.status() for d in self.drivers},
            "realtime": self.realtime_report.as_dict(),
            "forces": self.forces.status(),
            **({"online_change": self.online_changer.status()}
               if self.online_changer is not None else {}),
            **({"retain": self.retain.status()} if self.retain is not None else {}),
        }

    def variable_info(self) -> dict[str, dict[str, Any]]:
        """Declared properties of every variable and scalar block parameter."""
        out: dict[str, dict[str, Any]] = {}
        for v in self.image:
            out[v.name] = {
                "type": v.iec_type.value, "shape": list(v.shape), "area": v.area.value,
                "unit": v.unit, "writable": v.writable, "min": v.minimum, "max": v.maximum,
                "description": v.description,
            }
        for bname, block in self._blocks.items():
            for pname, port in type(block).ports_of("param").items():
                if port.shape == ():
                    out[f"{bname}.{pname}"] = {
                        "type": port.iec_type.value, "shape": [], "area": "P",
                        "unit": port.unit, "writable": True, "min": port.minimum,
                        "max": port.maximum, "description": port.doc,
                        "choices": list(port.choices) if port.choices else None,
                    }
        return out

    def blocks(self) -> Iterable[FunctionBlock]:
        """Every block instance."""
        return self._blocks.values()
