"""A cyclic task: latch inputs, call blocks in order, publish outputs, watch the time.

One cycle, as in TwinCAT: (1) latch inputs from the task's drivers into the process
image, each with quality and timestamp, then set the forced inputs; (2) call the
task's function blocks in their configured order; (3) set the forced outputs and
publish outputs to the drivers. The task measures its execution
time on the real clock (also on the virtual clock, so budgets can be checked faster
than real time) and its start lateness against the absolute deadline.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from runtime.binding import BlockCall
from runtime.drivers.base import Driver
from runtime.errors import NonFiniteOutputError
from runtime.faults import Fault, Severity
from runtime.forcing import ForceTable
from runtime.function_block import CycleContext
from runtime.stats import RunningStats


class WatchdogReaction(Enum):
    """What the PLC does when a task's watchdog trips."""

    WARN = "warn"
    STOP = "stop"
    SAFE_STATE = "safe_state"


@dataclass
class TaskBudgets:
    """Compliance limits checked by ``plc check-cycle`` (None: not checked).

    All in milliseconds except ``overruns`` and ``watchdog_trips`` (counts).
    ``jitter_p99_ms`` limits the 99th percentile of the start-to-start deviation:
    how far the time between two consecutive cycle starts strays from the
    scheduled step (real clock only).
    """

    exec_p50_ms: float | None = None
    exec_p99_ms: float | None = None
    exec_max_ms: float | None = None
    lateness_p99_ms: float | None = None
    lateness_max_ms: float | None = None
    overruns: int | None = None
    jitter_p99_ms: float | None = None
    watchdog_trips: int | None = None

    def as_dict(self) -> dict[str, float | int | None]:
        """JSON-friendly form."""
        return dict(self.__dict__)


@dataclass
class TaskConfig:
    """Static settings of a task.

    Attributes
    ----------
    name
        Task name.
    interval_s
        Cycle interval (s); a multiple of the PLC's base tick.
    priority
        Lower number runs first when several tasks are due on the same tick.
    watchdog_s
        A cycle longer than this counts as an overrun.
    watchdog_sensitivity
        Trip after this many overruns in a row, or on one cycle longer than
        ``watchdog_sensitivity * watchdog_s``.
    budgets
        Limits for ``plc check-cycle``.
    """

    name: str
    interval_s: float = 0.010
    priority: int = 10
    watchdog_s: float = 0.010
    watchdog_sensitivity: int = 3
    budgets: TaskBudgets = field(default_factory=TaskBudgets)


InputHook = Callable[[float], None]


class Task:
    """A configured cyclic task with its drivers and block calls.

    Parameters
    ----------
    config
        Static settings.
    drivers
        Devices whose inputs this task latches and whose outputs it publishes, in the
        order given (the latch order matters for co-simulation).
    calls
        Block calls in execution order.
    report
        Fault callback of the PLC.
    """

    def __init__(
        self,
        config: TaskConfig,
        drivers: list[Driver],
        calls: list[BlockCall],
        report: Callable[[Fault], None],
    ) -> None:
        self.config = config
        self.name = config.name
        self.drivers = drivers
        self.calls = calls
        for call in calls:
            call.block.task_interval_s = config.interval_s
        self.input_hooks: list[InputHook] = []
        self.publish_hooks: list[InputHook] = []
        """Called after the blocks, before the publish, with the cycle's time: a
        co-simulated plant finishing what its input hook started (not timed as exec)."""
        self.cycle_observers: list[Callable[[Task, float], None]] = []
        self.forces: ForceTable | None = None
        """The PLC's force table: forced inputs set after the latch, forced outputs
        before the publish hooks and the publish (:mod:`runtime.forcing`)."""
        self._report = report
        self.ctx = CycleContext(0.0, config.interval_s, 0, report)
        self.exec_stats = RunningStats()
        self.block_stats = [RunningStats() for _ in calls]
        self.lateness_stats = RunningStats()
        self.jitter_stats = RunningStats()
        self._last_lateness_s: float | None = None
        self.cycles = 0
        self.overruns = 0
        self.skipped = 0
        self.watchdog_trips = 0
        self._overrun_streak = 0
        self.last_exec_ms = 0.0
        self.await_timeout_s = 1.0
        self.answer_wait_s = 0.0
        """Real clock: how long (s) a cycle may wait before its latch for the answers its
        devices owe (:meth:`Driver.wait_for_answers`). 0 for real devices; a simulation
        sets it, because its devices share the host with the PLC."""
        self.answer_wait_stats = RunningStats()
        """Time (ms) the cycles waited for answers (when ``answer_wait_s`` > 0)."""
        self.warmup_cycles = 1
        """Leading cycles kept out of the statistics and the watchdog."""
        self.warmup_stats = RunningStats()
        """Execution time (ms) of the warm-up cycles (``plc run``'s start-up probe)."""

    def run_cycle(self, now_s: float, lateness_s: float, virtual: bool, logic: bool) -> bool:
        """Run one cycle.

        Parameters
        ----------
        now_s
            Clock time (s) of this cycle's deadline.
        lateness_s
            How late the cycle started on the real clock (0 on the virtual clock).
        virtual
            On the virtual clock, wait (bounded) for the answers the devices owe.
        logic
            Call the blocks (RUN); when False (STOP, ERROR) only the I/O runs, with
            outputs at their safe values.

        Returns
        -------
        bool
            True when the watchdog tripped on this cycle.

        Notes
        -----
        Execution time runs from the input latch to the end of the output publish. The
        virtual clock's bounded waits for device answers and the input hooks of a
        co-simulated plant come before it and are not counted.
        """
        ctx = self.ctx
        ctx.now_s = now_s
        ctx.cycle = self.cycles
        for d in self.drivers:
            d.now_s = now_s
            d.cycle = self.cycles
        if virtual:
            self._exchange(self._await, now_s)
        elif self.answer_wait_s > 0.0:
            self._wait_for_answers()
        if self.input_hooks:
            self._run_hooks(self.input_hooks, "input", now_s)
        # Execution time starts at the latch: the virtual clock's waits for simulated
        # devices and the co-simulated plant (its hooks) are not the PLC's work.
        t0 = time.perf_counter()
        plant_s = 0.0
        latched = self._exchange(self._latch, now_s)
        forces = self.forces
        if forces is not None and forces.active:
            forces.apply_after_latch(now_s)
        # After a failed block nothing is published: the devices keep the last good
        # outputs until the PLC's safe state, taken right after this cycle.
        if not (latched and logic) or self._call_blocks(now_s):
            if forces is not None and forces.active:
                forces.apply_before_publish(now_s)
            if self.publish_hooks:
                plant_s = self._run_hooks(self.publish_hooks, "publish", now_s)
            self._exchange(self._publish, now_s)
        exec_ms = (time.perf_counter() - t0 - plant_s) * 1e3
        # Observers (trace recorder, a co-simulation's scoring) see this cycle's values
        # after the publish, outside the measured execution, like a Scope recording.
        for obs in self.cycle_observers:
            try:
                obs(self, now_s)
            except Exception as err:
                self._report(Fault(self.name, "observer_exception",
                                   f"cycle observer raised {type(err).__name__}: {err}",
                                   Severity.ERROR, now_s, self.cycles))
        self.last_exec_ms = exec_ms
        self.cycles += 1
        if self.cycles <= self.warmup_cycles:
            # The first cycle pays for first calls (lazy allocations, page faults after
            # mlockall, a cold-start pose search); it is not what the task costs.
            self.warmup_stats.add(exec_ms)
            return False
        self.exec_stats.add(exec_ms)
        if not virtual:
            self.lateness_stats.add(max(0.0, lateness_s) * 1e3)
            self._add_jitter(lateness_s)
        return self._watchdog(exec_ms)

    def _run_hooks(self, hooks: list[InputHook], kind: str, now_s: float) -> float:
        """Call ``hooks``; an exception is an ERROR fault. Returns the time taken (s)."""
        t0 = time.perf_counter()
        for hook in hooks:
            try:
                hook(now_s)
            except Exception as err:
                self._report(Fault(self.name, f"{kind}_hook_exception",
                                   f"{kind} hook raised {type(err).__name__}: {err}",
                                   Severity.ERROR, now_s, self.cycles))
        return time.perf_counter() - t0

    def _wait_for_answers(self) -> None:
        """Give simulated devices up to ``answer_wait_s`` to answer (not timed as exec)."""
        t0 = time.perf_counter()
        deadline = t0 + self.answer_wait_s
        for d in self.drivers:
            try:
                d.wait_for_answers(max(0.0, deadline - time.perf_counter()))
            except Exception as err:  # a driver's bug: its latch reports it next
                d.report("wait_exception", f"wait_for_answers raised {type(err).__name__}: "
                         f"{err}", Severity.WARNING)
        self.answer_wait_stats.add((time.perf_counter() - t0) * 1e3)

    def _await(self, d: Driver, now_s: float) -> None:
        if not d.await_inputs(self.await_timeout_s):
            d.report("await_timeout", "device owed answers did not arrive in time",
                     Severity.WARNING)

    @staticmethod
    def _latch(d: Driver, now_s: float) -> None:
        d.read_inputs(now_s)

    @staticmethod
    def _publish(d: Driver, now_s: float) -> None:
        d.write_outputs(now_s)

    def _exchange(self, step: Callable[[Driver, float], None], now_s: float) -> bool:
        """Latch or publish every device; False when one raised (reported as a fault).

        A driver reports its device's faults itself and keeps returning; an exception
        out of it is a bug of the driver, and the program must not run on its inputs.
        """
        ok = True
        for d in self.drivers:
            try:
                step(d, now_s)
            except Exception as err:
                ok = False
                self._report(Fault(d.name, "device_exception",
                                   f"device {d.name} raised {type(err).__name__}: {err}",
                                   Severity.ERROR, now_s, self.cycles))
        return ok

    def _call_blocks(self, now_s: float) -> bool:
        """Call the blocks in order; False when one raised, which ends the cycle.

        An exception in a block is a PLC exception, as in TwinCAT: an ERROR fault that
        names the block, and the PLC takes its safe state at the cycle boundary.
        """
        ctx = self.ctx
        perf = time.perf_counter
        for call, st in zip(self.calls, self.block_stats, strict=True):
            tb = perf()
            try:
                call.load_inputs()
                call.block.call(ctx)
                call.store_outputs(now_s)
            except NonFiniteOutputError as err:
                self._report(Fault(call.block.name, "nonfinite_output", str(err),
                                   Severity.ERROR, now_s, self.cycles))
                return False
            except Exception as err:
                self._report(Fault(call.block.name, "block_exception",
                                   f"block {call.block.name} raised {type(err).__name__}: "
                                   f"{err}{_where(err)}", Severity.ERROR, now_s, self.cycles))
                return False
            st.add((perf() - tb) * 1e3)
        return True

    def _add_jitter(self, lateness_s: float) -> None:
        """Start-to-start deviation (ms): the change of lateness between two cycles.

        The start of a cycle is its deadline plus its lateness, so the deviation of
        the start-to-start time from the scheduled step is the difference of the two
        latenesses (a skipped deadline widens the scheduled step, it is no jitter).
        """
        last = self._last_lateness_s
        self._last_lateness_s = lateness_s
        if last is not None:
            self.jitter_stats.add(abs(lateness_s - last) * 1e3)

    def reset_stats(self) -> None:
        """Forget the timing statistics and counters (end of a warm-up).

        The cycle count and the watchdog's present streak are kept.
        """
        self.exec_stats.reset()
        self.lateness_stats.reset()
        self.jitter_stats.reset()
        self.answer_wait_stats.reset()
        for st in self.block_stats:
            st.reset()
        self._last_lateness_s = None
        self.overruns = 0
        self.skipped = 0
        self.watchdog_trips = 0

    def _watchdog(self, exec_ms: float) -> bool:
        wd_ms = self.config.watchdog_s * 1e3
        if exec_ms <= wd_ms:
            self._overrun_streak = 0
            return False
        self.overruns += 1
        self._overrun_streak += 1
        n = self.config.watchdog_sensitivity
        if self._overrun_streak >= n or exec_ms > n * wd_ms:
            self.watchdog_trips += 1
            self._overrun_streak = 0
            return True
        return False

    def stats(self) -> dict[str, Any]:
        """Statistics readable while running (JSON-friendly)."""
        return {
            "interval_ms": round(self.config.interval_s * 1e3, 6),
            "priority": self.config.priority,
            "cycles": self.cycles,
            "exec_ms": self.exec_stats.as_dict(),
            "lateness_ms": self.lateness_stats.as_dict(),
            "jitter_ms": self.jitter_stats.as_dict(),
            "overruns": self.overruns,
            "skipped": self.skipped,
            **({"answer_wait_ms": self.answer_wait_stats.as_dict()}
               if self.answer_wait_s > 0.0 else {}),
            "watchdog_trips": self.watchdog_trips,
            "histogram": self.exec_stats.histogram(trim=True),
            "blocks_exec_ms": {c.block.name: st.as_dict()
                               for c, st in zip(self.calls, self.block_stats, strict=True)},
            "budgets": self.config.budgets.as_dict(),
        }


def _where(err: BaseException) -> str:
    """`` at FILE:LINE`` of the innermost frame of a traceback, or ``""``."""
    tb = err.__traceback__
    if tb is None:
        return ""
    while tb.tb_next is not None:
        tb = tb.tb_next
    filename = tb.tb_frame.f_code.co_filename
    if filename.startswith("<"):
        return ""  # generated code (Structured Text): its error names the source line
    return f" (at {filename}:{tb.tb_lineno})"
