"""Prepare an online change off the cycle thread: new instances, wiring, transfer plans.

From the running PLC, the project it was built from and a changed project (loaded and
validated), :func:`prepare_swap` makes the :class:`~runtime.online_swap.PreparedSwap`
the cycle thread switches to: the new process-image table (the running variables kept,
new ones for the added and retyped memory variables), every task's new call list
(the axes' calls as they are), the new instances of the added blocks and of the kept
blocks whose class or wiring changed (made and initialised here, ``FB_init``
included), each with its state-transfer plan, and the parameter writes of the kept
instances. The running PLC is only read.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

from function_blocks.motion.axis_block import AxisBlock
from function_blocks.motion.axis_cycle import AxisCycle
from io_config.builder import _block_call
from io_config.change_set import ChangeSet
from io_config.project import Project
from runtime.binding import BlockCall
from runtime.errors import ConfigError, PlcError
from runtime.function_block import FunctionBlock
from runtime.motion.axis import McAxis
from runtime.online_swap import BlockReplacement, PreparedSwap
from runtime.plc import Plc
from runtime.process_image import ProcessImage, Variable
from runtime.state_transfer import StateTransfer, plan_transfer

_DECLARED = ("unit", "minimum", "maximum", "writable", "description", "initial",
             "safe_value", "address", "drive_command", "force_allowed")


@dataclass
class Preparation:
    """A prepared change and what it will do to each instance.

    Attributes
    ----------
    swap
        What the cycle thread applies.
    state
        block -> its transfer (``copied``, ``initialised``, ``dropped``), for the kept
        blocks with a new instance.
    kept_instances
        Kept blocks whose running instance goes on (same class, same wiring).
    refusals
        What the running PLC refuses (a forced variable removed or retyped); the swap
        must not be applied when any.
    """

    swap: PreparedSwap
    state: dict[str, StateTransfer] = field(default_factory=dict)
    kept_instances: list[str] = field(default_factory=list)
    refusals: list[str] = field(default_factory=list)


def prepare_swap(plc: Plc, old: Project, new: Project, change: ChangeSet) -> Preparation:
    """Build everything the switch to ``new`` needs, changing nothing in ``plc``.

    Raises
    ------
    ConfigError
        A block refuses its new settings at construction (``FILE:LINE:COL``).
    """
    forced = {f.name for f in plc.forces.forces()}
    refusals = [f"variables.{n}: forced; release the force before removing or retyping "
                f"it" for n in sorted(forced & (set(change.variables.removed)
                                                | set(change.variables.retyped)))]
    staging, updates = _staging_image(plc.image, new, change)
    calls = {c.block.name: c for t in plc.tasks for c in t.calls}
    axes: dict[str, McAxis] = {n: a for t in plc.tasks for n, a in t.ctx.axes.items()}
    swap = PreparedSwap(task_calls={}, variables=staging.variables, variable_updates=updates)
    prep = Preparation(swap, refusals=refusals)
    replace = set(change.blocks.code_changed) | set(change.blocks.recompiled) | set(
        change.blocks.wiring_changed)
    retyped = set(change.variables.retyped)
    globals_done: set[int] = set()
    for task in plc.tasks:
        spec = new.tasks[task.name]
        out: list[BlockCall] = [c for c in task.calls if isinstance(c.block, AxisCycle)]
        for bname in spec.blocks:
            old_call = calls.get(bname)
            wired = old_call is not None and any(
                v.name in retyped for b in (*old_call.inputs, *old_call.outputs)
                for v in b.variables)
            if old_call is not None and bname not in replace and not wired:
                out.append(old_call)
                prep.kept_instances.append(bname)
                for key, value in change.blocks.params_changed.get(bname, {}).items():
                    swap.param_writes.append(
                        (old_call.block, key, _checked(new, bname, old_call.block, key,
                                                       value["to"])))
                continue
            call = _new_call(new, staging, bname, task.config.interval_s, axes)
            out.append(call)
            if old_call is not None:
                keep = frozenset(change.blocks.params_changed.get(bname, {}))
                transfer = plan_transfer(old_call.block, call.block, keep)
                swap.replaced.append(BlockReplacement(old_call.block, call.block, transfer))
                prep.state[bname] = transfer
                _library_globals(old_call.block, call.block, swap, globals_done)
        swap.task_calls[task.name] = out
    swap.removed = [calls[n].block for n in change.blocks.removed if n in calls]
    return prep


def _staging_image(image: ProcessImage, new: Project, change: ChangeSet
                   ) -> tuple[ProcessImage, list[tuple[Variable, dict[str, Any]]]]:
    """The new variable table: running objects for the kept, fresh ones for the others."""
    staging = ProcessImage()
    updates: list[tuple[Variable, dict[str, Any]]] = []
    fresh = set(change.variables.added) | set(change.variables.retyped)
    for name, var in new.variables.items():
        if name in fresh or name not in image:
            staging.add(copy.deepcopy(var))
            continue
        live = image[name]
        staging.add(live)
        if name in change.variables.redeclared:
            updates.append((live, {k: copy.deepcopy(getattr(var, k)) for k in _DECLARED}))
    return staging, updates


def _new_call(project: Project, image: ProcessImage, name: str, interval_s: float,
              axes: dict[str, McAxis]) -> BlockCall:
    """A new instance of block ``name``, initialised and wired (as the builder does)."""
    try:
        call = _block_call(project, image, name)
    except (PlcError, ValueError, TypeError, KeyError) as err:
        spec = project.blocks[name]
        loc = project.diagnostics.locate(spec.path)
        raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: blocks.{name}: cannot "
                           f"create the block: {err}"]) from err
    call.block.task_interval_s = interval_s
    if isinstance(call.block, AxisBlock) and call.block.Axis in axes:
        call.block.bind_axis(axes[call.block.Axis])
    return call


def _checked(project: Project, bname: str, block: FunctionBlock, key: str, value: Any) -> Any:
    """A changed parameter of a kept instance, checked as an operator's write is."""
    try:
        return block.validate_param(key, value)
    except ValueError as err:
        loc = project.diagnostics.locate(project.blocks[bname].path)
        raise ConfigError([f"{loc.file}:{loc.line}:{loc.column}: blocks.{bname}.params."
                           f"{key}: the running block refuses {value!r}: {err}"]) from err


def _library_globals(old: FunctionBlock, new: FunctionBlock, swap: PreparedSwap,
                     done: set[int]) -> None:
    """The VAR_GLOBAL of a recompiled ST library carried into the new library's."""
    old_g = _globals_of(old)
    new_g = _globals_of(new)
    if old_g is None or new_g is None or old_g is new_g or id(new_g) in done:
        return
    done.add(id(new_g))
    swap.other_transfers.append((old_g, new_g, plan_transfer(old_g, new_g)))


def _globals_of(block: FunctionBlock) -> Any:
    call = getattr(type(block), "call", None)
    namespace = getattr(call, "__globals__", None)
    if not isinstance(namespace, dict) or not namespace.get("__name__", "").startswith(
            "st_generated_"):
        return None
    return namespace.get("_G")
