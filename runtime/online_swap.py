"""The switch of an online change: a prepared program, handed to the cycle thread.

Everything an online change needs is made off the cycle thread (the project loaded and
checked, ST compiled, the new block instances made and initialised, the calls wired,
the state-transfer plans drawn: :mod:`io_config.online_preparation`) into one
:class:`PreparedSwap`. It is handed over through a one-slot :class:`SwapHandoff`; the
cycle thread takes it at the next cycle boundary (before the due tasks) and applies it
in one step (:func:`apply_swap`): the removed instances' ``FB_exit``, the kept
instances' state into their replacements, the process image's new variable table, each
task's new call list. No cycle ever sees half a change. The switch's cost is measured
and reported with the outcome.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

from runtime.binding import BlockCall
from runtime.errors import StateError
from runtime.faults import Fault, Severity
from runtime.function_block import FunctionBlock
from runtime.process_image import ProcessImage, Variable
from runtime.state_transfer import StateTransfer
from runtime.stats import RunningStats
from runtime.task import Task


@dataclass
class BlockReplacement:
    """A kept block whose instance is replaced (code or wiring changed).

    Attributes
    ----------
    old, new
        The running instance and its replacement, made and initialised off the cycle.
    transfer
        What ``new`` takes from ``old`` at the switch.
    """

    old: FunctionBlock
    new: FunctionBlock
    transfer: StateTransfer


@dataclass
class PreparedSwap:
    """A new program, ready for the switch.

    Attributes
    ----------
    task_calls
        Per task name, its complete new call list (the axes' calls kept as they are).
    variables
        The process image's new table: the running :class:`Variable` objects of the
        kept variables (devices and drivers keep theirs), new ones for the added and
        retyped memory variables.
    variable_updates
        Kept variables whose declaration changed in other respects (limits, unit,
        ``writable``, description), with their new attribute values.
    replaced
        Kept blocks with a new instance, and their transfers.
    removed
        Instances no longer in the program: their ``FB_exit`` runs at the switch.
    param_writes
        Kept instances (same class, same wiring) whose parameters the project changed:
        set as an operator's write would be (``set_param``), values checked already.
    other_transfers
        (old, new, plan) of state outside the blocks: a recompiled ST library's
        VAR_GLOBAL.
    """

    task_calls: dict[str, list[BlockCall]]
    variables: dict[str, Variable]
    variable_updates: list[tuple[Variable, dict[str, Any]]] = field(default_factory=list)
    replaced: list[BlockReplacement] = field(default_factory=list)
    removed: list[FunctionBlock] = field(default_factory=list)
    param_writes: list[tuple[FunctionBlock, str, Any]] = field(default_factory=list)
    other_transfers: list[tuple[Any, Any, StateTransfer]] = field(default_factory=list)


@dataclass(frozen=True)
class SwapOutcome:
    """How the switch went.

    Attributes
    ----------
    switch_ms
        Time the cycle thread spent on the switch (ms, perf counter).
    time_s
        PLC time of the boundary it happened at (s).
    cycle
        The first task's cycle count at that boundary: the first cycle of the new
        program.
    warnings
        Problems met at the switch, also reported as WARNING faults (an ``FB_exit``
        that raised, a parameter the block refused).
    first_cycle_exec_ms
        Per task due at that boundary, the execution time (ms) of its first cycle of
        the new program (first calls of new code included).
    """

    switch_ms: float
    time_s: float
    cycle: int
    warnings: tuple[str, ...] = ()
    first_cycle_exec_ms: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        return {"switch_ms": round(self.switch_ms, 4), "time_s": round(self.time_s, 6),
                "cycle": self.cycle, "warnings": list(self.warnings),
                "first_cycle_exec_ms": dict(self.first_cycle_exec_ms)}


class SwapHandoff:
    """One slot between the thread that prepares a change and the cycle thread.

    :meth:`offer` (any thread) refuses while a change is pending; the cycle thread
    checks :attr:`pending` (one attribute read per boundary), :meth:`take` s it and
    :meth:`finish` es it; the offering thread waits in :meth:`wait`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._slot: PreparedSwap | None = None
        self._taken: PreparedSwap | None = None
        self._done = threading.Event()
        self._outcome: SwapOutcome | None = None

    @property
    def pending(self) -> bool:
        """A change waits for the next boundary."""
        return self._slot is not None

    def offer(self, swap: PreparedSwap) -> None:
        """Hand ``swap`` to the cycle thread.

        Raises
        ------
        StateError
            Another change is pending or being applied.
        """
        with self._lock:
            if self._slot is not None or self._taken is not None:
                raise StateError("another online change is being applied")
            self._done.clear()
            self._outcome = None
            self._slot = swap

    def withdraw(self) -> bool:
        """Take back a change the cycle thread has not taken; False when it had."""
        with self._lock:
            if self._slot is None:
                return False
            self._slot = None
            return True

    def take(self) -> PreparedSwap | None:
        """The pending change, now owned by the cycle thread."""
        with self._lock:
            swap, self._slot = self._slot, None
            self._taken = swap
            return swap

    def finish(self, outcome: SwapOutcome) -> None:
        """Record the outcome of the change taken (cycle thread)."""
        with self._lock:
            self._taken = None
            self._outcome = outcome
        self._done.set()

    def wait(self, timeout_s: float) -> SwapOutcome | None:
        """The outcome, or None when the change was not applied within ``timeout_s``."""
        if not self._done.wait(timeout_s):
            return None
        return self._outcome


class OnlineChanger(Protocol):
    """What a PLC hands an online change request to (it knows the project)."""

    def change(self, config: str | None, dry_run: bool, by: str) -> dict[str, Any]:
        """Load ``config`` (None: the running project's file), answer its change set,
        and unless ``dry_run`` switch to it; ``by`` names who asks (audited)."""
        ...

    def status(self) -> dict[str, Any]:
        """``{"count": N, "last": {...} | None}`` for ``/api/status``."""
        ...


def apply_swap(swap: PreparedSwap, image: ProcessImage, tasks: list[Task],
               report: Any, time_s: float) -> tuple[dict[str, FunctionBlock], list[str]]:
    """Switch to the prepared program (cycle thread, between two cycles).

    Returns
    -------
    tuple
        The new instances by name, and the warnings (each also reported as a fault).
    """
    warnings: list[str] = []
    for block in swap.removed:
        _exit(block, report, time_s, warnings)
    for r in swap.replaced:
        r.transfer.apply(r.old, r.new)
    for old, new, plan in swap.other_transfers:
        plan.apply(old, new)
    for block, key, value in swap.param_writes:
        try:
            block.set_param(key, value)
        except Exception as err:  # checked before: the block's state refuses it now
            text = f"{block.name}.{key}: new value refused at the switch: {err}"
            warnings.append(text)
            report(Fault(block.name, "online_change_param_refused", text, Severity.WARNING,
                         time_s))
    for var, attributes in swap.variable_updates:
        for key, value in attributes.items():
            setattr(var, key, value)
    image.variables = swap.variables
    for task in tasks:
        calls = swap.task_calls.get(task.name)
        if calls is None:
            continue
        stats = {c.block.name: s for c, s in zip(task.calls, task.block_stats, strict=True)}
        task.block_stats = [stats.get(c.block.name) or RunningStats() for c in calls]
        task.calls = calls
    blocks = {c.block.name: c.block for t in tasks for c in t.calls}
    return blocks, warnings


def _exit(block: FunctionBlock, report: Any, time_s: float, warnings: list[str]) -> None:
    """``FB_exit`` of a removed ST instance (Python blocks have none)."""
    st_exit = getattr(block, "st_exit", None)
    if st_exit is None:
        return
    try:
        st_exit()
    except Exception as err:
        text = f"FB_exit of {block.name} raised {type(err).__name__}: {err}"
        warnings.append(text)
        report(Fault(block.name, "online_change_exit_failed", text, Severity.WARNING,
                     time_s))


def measured(start: float) -> float:
    """Milliseconds since ``start`` (perf counter)."""
    return (time.perf_counter() - start) * 1e3
