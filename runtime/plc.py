"""The PLC: process image, tasks, drivers and blocks, run on a clock.

States (``PlcState``): STOP (I/O runs, blocks do not, outputs at their safe values),
RUN, ERROR (the safe state: drivers quick-stopped and disabled, outputs at their safe
values, waiting for an acknowledge). Commands from other threads (HMI, Ctrl-C) are
queued and applied by the cycle thread between cycles, so nothing outside the cycle
ever touches its data in place.

:class:`Plc` is made of its parts, each in its own module: the lifecycle (state, faults,
commands: :mod:`runtime.plc_lifecycle`), the cycle execution (:mod:`runtime.plc_cycle`),
what outside threads read and write by name (:mod:`runtime.operator_access`), the
forces (:mod:`runtime.forcing`), the snapshots (:mod:`runtime.plc_snapshots`) and the
online change's handoff (:mod:`runtime.online_swap`). Here: boot, shutdown, and the API
the HMI, the commands and the tests call.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from runtime.clock import Clock, RealClock
from runtime.drivers.base import Driver
from runtime.errors import DriverError, PlcError, StateError
from runtime.fault_sink import FaultSink
from runtime.faults import Fault, Severity
from runtime.forcing import ForceTable
from runtime.function_block import FunctionBlock
from runtime.online_swap import OnlineChanger, SwapOutcome
from runtime.operator_access import OperatorAccess
from runtime.plc_cycle import PlcCycle
from runtime.plc_lifecycle import PlcLifecycle
from runtime.plc_settings import PlcSettings as PlcSettings  # re-exported: the PLC's API
from runtime.plc_snapshots import Snapshot as Snapshot
from runtime.plc_snapshots import SnapshotPublisher
from runtime.plc_state import PlcCommand as PlcCommand
from runtime.plc_state import PlcState as PlcState
from runtime.process_image import ProcessImage
from runtime.realtime import RealtimeReport, apply_realtime, release_realtime
from runtime.retain import RetainStore
from runtime.scheduler import Scheduler
from runtime.task import Task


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
        self.sink = faults if faults is not None else FaultSink()
        self.retain = retain
        self.lifecycle = PlcLifecycle(image, tasks, drivers, self.sink)
        """State, faults and operator commands (:mod:`runtime.plc_lifecycle`)."""
        self.faults: list[Fault] = self.lifecycle.faults
        """Faults handled so far, oldest first."""
        self.access = OperatorAccess(
            image, {c.block.name: c.block for t in tasks for c in t.calls}, self.sink.report)
        """Variables and block parameters by name, the queued writes
        (:mod:`runtime.operator_access`)."""
        self.forces = ForceTable(image)
        """Forced variables and their audit (:mod:`runtime.forcing`); in memory only."""
        self.snapshots = SnapshotPublisher(image, tasks, self.access, self.sink.report,
                                           self.forces.applied)
        """The published snapshots (:mod:`runtime.plc_snapshots`)."""
        for task in tasks:
            task.forces = self.forces
        self.online_changer: OnlineChanger | None = None
        """What loads, checks and prepares an online change from a project file (set by
        ``plc run``, which knows the project); None: no online change."""
        self.scheduler = Scheduler(tasks, self.settings.base_tick_s)
        self.cycle = PlcCycle(image, tasks, self.scheduler, self.settings, self.lifecycle,
                              self.access, self.snapshots, self.forces)
        """The cycle loop and the work at its boundaries (:mod:`runtime.plc_cycle`)."""
        self.cycle_gate = self.cycle.gate
        """The cycle's idle time for background work (:attr:`PlcCycle.gate`)."""
        self.swaps = self.cycle.swaps
        """The handoff of a prepared online change (:attr:`PlcCycle.swaps`)."""
        self.realtime_report = RealtimeReport()
        self.end_hooks: list[Callable[[], None]] = []
        self._opened = False
        self._booted = False
        self._io_threads: list[threading.Thread] = []
        self._extra_rt_threads: list[threading.Thread] = []

    @property
    def time_s(self) -> float:
        """PLC time (s): the deadline of the last tick run."""
        return self.cycle.time_s

    @property
    def ticks(self) -> int:
        """Base ticks run so far."""
        return self.cycle.ticks

    # -- state, faults and commands ---------------------------------------------

    @property
    def state(self) -> PlcState:
        """STOP, RUN or ERROR."""
        return self.lifecycle.state

    def report(self, fault: Fault) -> None:
        """Raise a fault; thread-safe, handled at the next cycle boundary."""
        self.sink.report(fault)

    def command(self, name: str) -> None:
        """Queue an operator command by name (thread-safe), applied at the next cycle
        boundary; raises as :meth:`PlcLifecycle.queue` (unknown, or not accepted now)."""
        self.lifecycle.queue(name)

    def active_faults(self) -> list[Fault]:
        """Faults of ERROR severity not yet acknowledged."""
        return self.lifecycle.active_faults()

    # -- writes and forces from outside -----------------------------------------

    def write_variable(self, name: str, value: Any) -> None:
        """Check a write of a writable variable or a block parameter ``<block>.<param>``
        now and apply it at the next cycle boundary (thread-safe); raises as
        :meth:`OperatorAccess.queue_write` (unknown, not writable, wrong value)."""
        self.access.queue_write(name, value)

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
        self.access.check_forceable(name)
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
        self.cycle.safe_outputs = [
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
            state = self.state
            self.lifecycle.enter(PlcState.STOP if state is not PlcState.ERROR else state,
                                 self.time_s)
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
        self.cycle.request_stop()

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
        self.cycle.run(self.clock, self.retain, duration_s, self.realtime_report.gc_frozen,
                       None if progress is None else lambda: progress(self),
                       progress_interval_s, until)

    def _prepare_run(self) -> None:
        """Boot on the first run (open, retained values, autostart); OS settings."""
        booting = not self._booted
        self._booted = True
        if not self._opened:
            self.open()
        if booting and self.retain is not None:
            self.retain.restore(self.image, self.access.blocks, self.report)
            self.retain.start()
        release_realtime(self.realtime_report)  # a resumed run applies them afresh
        self.realtime_report = apply_realtime(self.settings.realtime, not self.clock.is_virtual,
                                              self._io_threads)
        # Autostart belongs to the boot: a resumed run keeps an operator's STOP.
        if (booting and self.settings.autostart and self.state is PlcState.STOP
                and not self.faults):
            self.lifecycle.state = PlcState.RUN

    # -- online change ------------------------------------------------------------

    @property
    def last_switch(self) -> SwapOutcome | None:
        """How the last online change's switch went (None: no change yet)."""
        return self.cycle.last_switch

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
        # From RUN to STOP; in ERROR or STOP the safe state is sent again.
        self.lifecycle.enter(PlcState.STOP if self.state is PlcState.RUN else self.state,
                             self.time_s)
        cycles0 = sum(t.cycles for t in self.tasks)
        t0 = self.scheduler.deadline_s(self.ticks)
        # The observers (trace, a scenario's scoring) record the run, not its stop, so
        # that a run of N cycles is N trace rows; the stop has its own report.
        observers = [t.cycle_observers for t in self.tasks]
        for t in self.tasks:
            t.cycle_observers = []
        self.cycle.stopping = True
        try:
            self.run(timeout_s, until=lambda: all(d.safe_state_reached() for d in self.drivers))
        finally:
            self.cycle.stopping = False
            for t, kept in zip(self.tasks, observers, strict=True):
                t.cycle_observers = kept
        return ShutdownReport(sum(t.cycles for t in self.tasks) - cycles0,
                              self.scheduler.deadline_s(self.ticks) - t0,
                              all(d.safe_state_reached() for d in self.drivers))

    # -- views for the HMI and reports ------------------------------------------

    def add_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Call ``sink(snapshot)`` on the cycle thread each time a snapshot is published.

        A sink must be quick and must not block (e.g. one copy into shared memory); one
        that raises is reported as a WARNING fault and removed, the cycle goes on.
        """
        self.snapshots.add_sink(sink)

    def remove_snapshot_sink(self, sink: Callable[[Snapshot], object]) -> None:
        """Stop calling ``sink`` (thread-safe; unknown sinks are ignored)."""
        self.snapshots.remove_sink(sink)

    def make_snapshot(self) -> Snapshot:
        """A fresh snapshot of the image and the scalar block parameters, not published."""
        return self.snapshots.make(self.time_s)

    def snapshot(self) -> Snapshot:
        """The latest immutable copy of the process image: (time_s, cycle, values)."""
        return self.snapshots.latest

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
        return self.access.variable_info()

    def blocks(self) -> Iterable[FunctionBlock]:
        """Every block instance."""
        return self.access.blocks.values()
