"""Benchmark of the main job: the whole capsule cycle and each of its blocks, with the
simulated devices in-process, on the virtual clock (execution timed on the real clock)
and in real time (lateness), plus the tracking speed sweep."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from io_config.builder import make_clock
from tools.run.project_loading import load
from tools.simulation.machine import SimulatedMachine
from tools.simulation.project_simulation import running_plc

CAPSULE = Path(__file__).resolve().parents[2] / "io_config" / "capsule_tracking.yaml"


def run_main_job(config: Path, scenario: str, duration_s: float, virtual: bool,
         overrides: list[str] | None = None) -> dict[str, Any]:
    project = load(str(config), overrides or [])
    clock = make_clock(project, virtual)
    machine = SimulatedMachine.from_project(project, scenario, clock)
    assert machine is not None, f"{config} has no simulation section"
    with running_plc(project, clock, machine) as plc:
        t0 = time.perf_counter()
        plc.run(duration_s)
        wall = time.perf_counter() - t0
        task = plc.tasks[0]
        st = task.stats()
        return {
            "scenario": scenario,
            "virtual_time": virtual,
            "duration_s": duration_s,
            "wall_s": round(wall, 3),
            "speedup_vs_real_time": round(duration_s / wall, 2),
            "cycles": task.cycles,
            "exec_ms": st["exec_ms"],
            "lateness_ms": st["lateness_ms"],
            "overruns": st["overruns"],
            "blocks_exec_ms": st["blocks_exec_ms"],
            "devices": {d.name: d.stats.as_dict() for d in plc.drivers},
            "faults": [f.as_dict() for f in plc.faults],
            "report": machine.report(),
        }


def bench_capsule_cycle(duration_s: float = 20.0, config: Path = CAPSULE) -> dict[str, Any]:
    """The capsule task on the intestine path: virtual clock, then real time.

    Returns
    -------
    dict
        ``virtual`` and ``real_time`` runs, each with exec and lateness medians and
        p99, per-block execution, speed-up against real time and the accuracy report.
    """
    virtual = run_main_job(config, "intestine", duration_s, True)
    real = run_main_job(config, "intestine", min(duration_s, 10.0), False)
    return {"virtual": virtual, "real_time": real}


def tracking_speed_sweep(speeds_mm_s: tuple[float, ...] = (18.53, 50.0, 75.0, 100.0, 150.0),
                         limit_mm: float = 2.0, config: Path = CAPSULE) -> dict[str, Any]:
    """Intestine path at rising speeds: which speed is still tracked within ``limit_mm``.

    "Tracked within 2 mm" is read as: the worst planar error of the global estimate
    (FK(EE) + pose) against the true magnet stays below ``limit_mm`` over the scored
    samples, and the estimator never lost the track.
    """
    rows = []
    best = None
    for speed in speeds_mm_s:
        run = run_main_job(config, "intestine", _path_time_s(speed), True,
                   [f"simulation.intestine_speed_mm_s={speed}"])
        trk = run["report"]["tracking"]
        lost = run["report"]["localization"].get("lost_or_unconverged", 0)
        ok = trk.get("max_error_mm", float("inf")) < limit_mm and lost == 0
        rows.append({"speed_mm_s": speed, "rmse_mm": trk.get("rmse_mm"),
                     "max_error_mm": trk.get("max_error_mm"),
                     "max_array_offset_mm": trk.get("array_offset_max_mm"),
                     "lost_samples": lost, "within_limit": ok})
        if ok:
            best = speed
    return {"limit_mm": limit_mm, "runs": rows, "highest_speed_tracked_mm_s": best}


def _path_time_s(speed_mm_s: float) -> float:
    """Length of the intestine scenario at a speed (path 1110 mm, holds 2 s)."""
    from tools.twin.scenarios import build_scenario

    return float(build_scenario("intestine", speed_mm_s=speed_mm_s).duration_s)


def bench_drive_buses(duration_s: float = 5.0) -> dict[str, Any]:
    """What one cycle's drive exchange costs on CANopen and on Modbus TCP, same run.

    Runs the capsule project and its Modbus-drives variant on the virtual clock and
    times, per cycle, the drive device's latch (``read_inputs``) plus publish
    (``write_outputs``), which is what the cycle pays, and separately the virtual
    clock's wait for the simulated drives' answers (``await_inputs``).
    """
    import numpy as np

    from runtime.stats import summarize

    out: dict[str, Any] = {}
    for label, config in (("canopen", CAPSULE),
                          ("modbus_tcp", CAPSULE.with_name("capsule_tracking_modbus.yaml"))):
        project = load(str(config))
        clock = make_clock(project, True)
        machine = SimulatedMachine.from_project(project, "intestine", clock)
        assert machine is not None
        with running_plc(project, clock, machine) as plc:
            drives = next(d for d in plc.drivers if d.name == "drives")
            timings: dict[str, list[float]] = {"read": [], "write": [], "await": []}

            def timed(fn: Any, key: str, timings: dict[str, list[float]] = timings) -> Any:
                def wrapper(*args: Any) -> Any:
                    t0 = time.perf_counter()
                    result = fn(*args)
                    timings[key].append((time.perf_counter() - t0) * 1e3)
                    return result
                return wrapper

            drives.read_inputs = timed(drives.read_inputs, "read")  # type: ignore[method-assign]
            drives.write_outputs = timed(drives.write_outputs, "write")  # type: ignore[method-assign]
            drives.await_inputs = timed(drives.await_inputs, "await")  # type: ignore[method-assign]
            plc.run(duration_s)
            n = min(len(timings["read"]), len(timings["write"]))
            exchange = (np.array(timings["read"][:n]) + np.array(timings["write"][:n])).tolist()
            out[label] = {"exchange_ms": summarize(exchange),
                          "await_answers_ms": summarize(timings["await"]),
                          "cycles": plc.tasks[0].cycles}
    return out
