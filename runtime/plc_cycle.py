"""The cycle execution of a PLC: base ticks on the clock, and what each boundary does.

At every base tick the cycle thread drains the faults, restores the forced variables'
unforced values, applies the queued commands and writes, switches to a pending online
change, then runs each due task (blocks only in RUN, outputs at their safe values
otherwise). Between ticks it publishes a snapshot every ``snapshot_interval_s`` and
captures the retained values when they are due. Everything another thread asks for was
queued; only this thread touches the cycle's data.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from runtime.clock import Clock
from runtime.cycle_gate import CycleGate
from runtime.faults import Fault, Severity
from runtime.forcing import ForceTable
from runtime.online_swap import SwapHandoff, SwapOutcome, apply_swap, measured
from runtime.operator_access import OperatorAccess
from runtime.plc_lifecycle import PlcLifecycle
from runtime.plc_settings import PlcSettings
from runtime.plc_snapshots import SnapshotPublisher
from runtime.plc_state import PlcState
from runtime.process_image import ProcessImage, Variable
from runtime.realtime import collect_in_idle
from runtime.retain import RetainStore
from runtime.scheduler import Scheduler
from runtime.task import Task

# Compared for every due task: an enum member read through its class costs several times
# a global name on Python 3.11.
_RUN = PlcState.RUN
_ERROR = PlcState.ERROR


class PlcCycle:
    """The cycle loop of one PLC and the work at its boundaries.

    Parameters
    ----------
    image, tasks
        The process image and the tasks.
    scheduler
        Which tasks are due at which base tick.
    settings
        The PLC's settings (base tick, snapshot interval, watchdog reaction).
    lifecycle
        State, faults and commands (:mod:`runtime.plc_lifecycle`).
    access
        Queued writes, block parameters (:mod:`runtime.operator_access`).
    snapshots
        The snapshot publisher (:mod:`runtime.plc_snapshots`).
    forces
        The force table.
    """

    def __init__(self, image: ProcessImage, tasks: list[Task], scheduler: Scheduler,
                 settings: PlcSettings, lifecycle: PlcLifecycle, access: OperatorAccess,
                 snapshots: SnapshotPublisher, forces: ForceTable) -> None:
        self.image = image
        self.tasks = tasks
        self.scheduler = scheduler
        self.settings = settings
        self.lifecycle = lifecycle
        self.access = access
        self.snapshots = snapshots
        self.forces = forces
        self.gate = CycleGate()
        """Where background work in this process (an online change's preparation) waits
        for the cycle's idle time (:mod:`runtime.cycle_gate`)."""
        self.swaps = SwapHandoff()
        """The one-slot handoff of a prepared online change (:mod:`runtime.online_swap`)."""
        self.ticks = 0
        """Base ticks run so far (a resumed run goes on counting)."""
        self.time_s = 0.0
        """PLC time (s): the deadline of the present tick."""
        self.retain: RetainStore | None = None
        """The retained values of the present run (set by :meth:`run`)."""
        self.safe_outputs: list[tuple[Variable, Any]] = []
        """Each output and the value it takes outside RUN (set when the PLC opens)."""
        self.stopping = False
        """In the stop sequence: output forces wait, the devices get safe values."""
        self.last_switch: SwapOutcome | None = None
        """How the last online change's switch went."""
        self._stop_event = threading.Event()

    def request_stop(self) -> None:
        """Ask :meth:`run` to return after the current cycle (thread-safe)."""
        self._stop_event.set()

    def run(self, clock: Clock, retain: RetainStore | None, duration_s: float | None,
            collect_garbage: bool, progress: Callable[[], None] | None = None,
            progress_interval_s: float = 1.0,
            until: Callable[[], bool] | None = None) -> None:
        """Run the ticks on ``clock`` until ``duration_s`` of it (None: until
        :meth:`request_stop`), or after a tick whose tasks ran when ``until`` returns
        True; ``collect_garbage`` in the idle time (the collector is frozen);
        ``progress`` about every ``progress_interval_s`` of real time."""
        self.retain = retain
        snapshots = self.snapshots
        virtual = clock.is_virtual
        sched = self.scheduler
        tick = self.ticks
        # Deadlines are absolute from this run's first tick; a resumed run continues
        # the tick count (task cycle numbers and PLC time go on).
        start_s = clock.now() - sched.deadline_s(tick)
        end_s = None if duration_s is None else sched.deadline_s(tick) + duration_s - 1e-12
        next_progress = time.perf_counter() + progress_interval_s
        interval_s = self.settings.snapshot_interval_s
        base_tick_s = self.settings.base_tick_s
        perf = time.perf_counter
        gate = self.gate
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
                if self.time_s - snapshots.last_s >= interval_s and (
                        not virtual or perf() - snapshots.last_wall_s >= interval_s):
                    snapshots.publish(self.time_s)
                if retain is not None and retain.due(self.time_s):
                    self._capture_retained(retain)
                tick = sched.next_tick(tick)
                if until is not None and due and until():
                    self.ticks = tick
                    break
                if not virtual:
                    tick = sched.skip_to(tick, (clock.now() - start_s) / base_tick_s)
                    if collect_garbage:
                        collect_in_idle()
                self.ticks = tick
                if progress is not None and time.perf_counter() >= next_progress:
                    next_progress = time.perf_counter() + progress_interval_s
                    progress()
        finally:
            gate.close()
        self._stop_event.clear()
        if virtual:
            clock.sleep_until(start_s + sched.deadline_s(tick))
        snapshots.publish(self.time_s)

    def _capture_retained(self, retain: RetainStore) -> None:
        """Capture the retained values as they are without the forces."""
        forces = self.forces
        if not forces.active:
            retain.capture(self.time_s)
            return
        forces.restore()
        try:
            retain.capture(self.time_s)
        finally:
            forces.reapply()

    def _run_due_tasks(self, tick: int, lateness_s: float, virtual: bool) -> list[Task]:
        """One base tick: faults, forces and commands at the boundary, then each due task."""
        lifecycle = self.lifecycle
        time_s = self.time_s
        lifecycle.handle_faults(time_s)
        forces = self.forces
        forces.plc_time_s = time_s
        forces.sync()
        if forces.active:
            forces.restore()  # unforced values back, under the operator's writes
        lifecycle.apply_commands(time_s)
        self.access.apply_writes(time_s)
        lifecycle.handle_faults(time_s)
        due = self.scheduler.due(tick)
        # At a tick where tasks run: the switch's cost is seen with their first cycle.
        switched = self._switch_program() if self.swaps.pending and due else None
        for task in due:
            state = lifecycle.state
            logic = state is _RUN
            # The safe state and the stop sequence are not forced: outputs safe.
            forces.outputs_enabled = state is not _ERROR and not self.stopping
            if not logic:
                for v, safe in self.safe_outputs:
                    v.set(safe, timestamp_s=time_s)
            if task.run_cycle(time_s, lateness_s, virtual, logic):
                lifecycle.watchdog_tripped(task, self.settings.watchdog_reaction, virtual,
                                           time_s)
            lifecycle.handle_faults(time_s)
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
        report = self.lifecycle.sink.report
        try:
            blocks, warnings = apply_swap(swap, self.image, self.tasks, report, self.time_s)
            self.access.rebind(blocks)
            if self.retain is not None:
                self.retain.rebind(self.image, blocks)
        except Exception as err:  # a bug of ours, mid-switch: the program is not whole
            warnings.append(f"switch failed: {type(err).__name__}: {err}")
            report(Fault("plc", "online_change_failed", warnings[-1], Severity.ERROR,
                         self.time_s))
        return SwapOutcome(measured(t0), self.time_s,
                           self.tasks[0].cycles if self.tasks else 0, tuple(warnings))
