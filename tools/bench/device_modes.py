"""``plc bench --only device_modes``: the simulated devices in-process vs in their own process.

For each ``simulation.devices`` mode, the capsule main job on the intestine path:

``virtual``
    On the virtual clock for ``virtual_s``: wall time, speed-up against real time,
    exec p50/p99 and the tracking scores (which must agree between the modes).
``real_time``
    On the real clock, the isolation benchmark's ``baseline`` and ``cpu_hog`` cases
    (:func:`tools.bench.isolation.run_case`): exec and lateness p50/p99/max,
    overruns and faults.
"""

from __future__ import annotations

import sys
from typing import Any

from tools.bench.capsule import CAPSULE, run_main_job
from tools.bench.hmi import WATCHDOG_WARN
from tools.bench.isolation import Case, run_case
from tools.simulation.machine import DeviceMode

REAL_TIME_CASES = (Case.BASELINE, Case.CPU_HOG)


def bench_device_modes(virtual_s: float = 20.0, real_s: float = 10.0,
                       warmup_s: float = 2.0) -> dict[str, Any]:
    """Both device modes, virtual and real time (see the module docstring).

    Returns
    -------
    dict
        ``{mode: {"virtual": {...}, "real_time": {case: RUN}}}``, times in ms, speed-up
        as virtual seconds per wall second.
    """
    out: dict[str, Any] = {}
    for mode in DeviceMode:
        setting = f"simulation.devices={mode.value}"
        print(f"  device_modes: {mode.value}, virtual clock ...", file=sys.stderr, flush=True)
        run = run_main_job(CAPSULE, "intestine", virtual_s, True, [setting])
        entry: dict[str, Any] = {"virtual": {
            "wall_s": run["wall_s"],
            "speedup_vs_real_time": run["speedup_vs_real_time"],
            "exec_ms": {k: run["exec_ms"][k] for k in ("p50", "p99")},
            "tracking_rmse_mm": run["report"]["tracking"]["rmse_mm"],
            "faults": len(run["faults"]),
        }, "real_time": {}}
        for case in REAL_TIME_CASES:
            print(f"  device_modes: {mode.value}, real time, {case.value} ...",
                  file=sys.stderr, flush=True)
            try:
                entry["real_time"][case.value] = run_case(
                    case, real_s, warmup_s, "intestine", CAPSULE, [WATCHDOG_WARN, setting])
            except Exception as err:  # one broken case must not hide the others
                entry["real_time"][case.value] = {"error": f"{type(err).__name__}: {err}"}
        out[mode.value] = entry
    return out
