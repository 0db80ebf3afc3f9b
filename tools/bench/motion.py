"""Benchmark of a PLCopen csp axis: its cost per cycle beside the bare drive I/O.

One :class:`runtime.motion.axis.McAxis` on the role variables of a drive that follows
its target at once (no bus: the bus's own cost is the ``canopen`` group's), moving
back and forth between two targets with a new ``MC_MoveAbsolute`` each time the last
is done and a velocity move now and then; every cycle's ``McAxis.cycle`` is timed,
the cycles that replan included (a command is planned when it is given: that time is
reported apart, as ``plan_us``). The baseline, in the same run, is the floor any axis
pays: the same reads and writes of the drive's variables with no logic between.
"""

from __future__ import annotations

import time
from typing import Any

from runtime.drivers.cia402.roles import DriveVariables, declare_drive_variables
from runtime.drivers.cia402.state import Cia402State
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig
from runtime.motion.direction import Direction
from runtime.motion.state_diagram import AxisState
from runtime.process_image import ProcessImage
from runtime.stats import summarize

DT_S = 0.01
TARGET_MS = 0.05
"""The issue's target for the cost per csp axis per cycle (p50)."""


def _drive() -> DriveVariables:
    image = ProcessImage()
    for v in declare_drive_variables("bench", "axis"):
        image.add(v)
    roles = DriveVariables.resolve(image, "bench", "axis")
    roles.operation_enabled.value = True
    roles.state.value = Cia402State.OPERATION_ENABLED.value
    return roles


def _answer(roles: DriveVariables) -> None:
    """The drive follows at once: its next position is this cycle's target."""
    roles.position_actual.value = roles.target_position.value


def bench_motion_axis(cycles: int = 5000) -> dict[str, Any]:
    """Per-cycle cost (us) of a csp axis and of the bare drive I/O, ``cycles`` each.

    Returns
    -------
    dict
        ``axis_cycle_us`` and ``bare_io_us`` (summaries over the cycles), ``plan_us``
        (each command's planning), ``moves`` given, ``p50_ms`` and ``target_ms``.
    """
    roles = _drive()
    axis = McAxis("bench", roles, AxisConfig(
        counts_per_unit=1000.0, velocity=200.0, acceleration=2000.0, deceleration=2000.0,
        jerk=40000.0, following_error_window=5.0))
    axis.request_power(True)
    perf = time.perf_counter
    cycle_us: list[float] = []
    plan_us: list[float] = []
    targets = (150.0, -40.0)
    moves = 0
    command = None
    for k in range(cycles):
        t0 = perf()
        axis.cycle(k, DT_S)
        cycle_us.append((perf() - t0) * 1e6)
        if axis.state is AxisState.STANDSTILL or (command is not None and k % 400 == 0):
            t0 = perf()
            if moves % 5 == 4:
                command = axis.move_velocity(120.0, Direction.NEGATIVE)
            else:
                command = axis.move_absolute(targets[moves % 2], 180.0)
            plan_us.append((perf() - t0) * 1e6)
            moves += 1
        _answer(roles)
    bare_us: list[float] = []
    for _ in range(cycles):
        t0 = perf()
        _bare_io(roles)
        bare_us.append((perf() - t0) * 1e6)
    axis_s = summarize(cycle_us)
    return {"cycles": cycles, "moves": moves, "axis_cycle_us": axis_s,
            "bare_io_us": summarize(bare_us), "plan_us": summarize(plan_us),
            "p50_ms": round(axis_s["p50"] / 1000.0, 5), "target_ms": TARGET_MS}


def _bare_io(roles: DriveVariables) -> None:
    """What an axis reads and writes each cycle, nothing more."""
    counts = int(roles.position_actual.value)
    _ = (roles.position_actual.quality, int(roles.state.value), bool(roles.fault.value),
         bool(roles.operation_enabled.value))
    roles.enable.value = True
    roles.fault_reset.value = False
    roles.target_position.value = counts
