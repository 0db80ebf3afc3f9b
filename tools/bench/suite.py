"""``plc bench``: medians and p99 of the runtime, the estimator, the fieldbus exchanges,
the whole capsule cycle, each function block and a PLCopen csp axis, each beside a
baseline measured in the same run."""

from __future__ import annotations

import platform
import sys
import time
from collections.abc import Callable
from typing import Any

Group = Callable[[bool], dict[str, Any]]


def _runtime(quick: bool) -> dict[str, Any]:
    from tools.bench.runtime import run_runtime_bench

    return run_runtime_bench(cycles=100 if quick else 500)


def _estimator(quick: bool) -> dict[str, Any]:
    from tools.bench.estimator import run_estimator_bench

    return run_estimator_bench(n_samples=100 if quick else 300)


def _canopen(quick: bool) -> dict[str, Any]:
    from tools.bench.canopen import bench_canopen_exchange

    return bench_canopen_exchange(cycles=200 if quick else 1000)


def _modbus(quick: bool) -> dict[str, Any]:
    from tools.bench.modbus import bench_modbus_read

    return bench_modbus_read(cycles=200 if quick else 1000)


def _fieldbus_mapping(quick: bool) -> dict[str, Any]:
    from tools.bench.fieldbus import bench_fieldbus_mapping

    return bench_fieldbus_mapping(cycles=100 if quick else 500)


def _capsule(quick: bool) -> dict[str, Any]:
    from tools.bench.capsule import bench_capsule_cycle

    return bench_capsule_cycle(duration_s=3.0 if quick else 20.0)


def _drive_buses(quick: bool) -> dict[str, Any]:
    from tools.bench.capsule import bench_drive_buses

    return bench_drive_buses(duration_s=2.0 if quick else 10.0)


def _tracking_speed(quick: bool) -> dict[str, Any]:
    from tools.bench.capsule import tracking_speed_sweep

    return tracking_speed_sweep((18.53, 50.0, 100.0) if quick else
                                (18.53, 50.0, 75.0, 100.0, 150.0))


def _hmi(quick: bool) -> dict[str, Any]:
    from tools.bench.hmi import bench_hmi_disturbance

    return dict(bench_hmi_disturbance(duration_s=3.0 if quick else 10.0))


def _isolation(quick: bool) -> dict[str, Any]:
    from tools.bench.isolation import bench_isolation

    return bench_isolation(duration_s=3.0 if quick else 10.0, warmup_s=1.0 if quick else 2.0)


def _device_modes(quick: bool) -> dict[str, Any]:
    from tools.bench.device_modes import bench_device_modes

    return bench_device_modes(virtual_s=5.0 if quick else 20.0, real_s=3.0 if quick else 10.0,
                              warmup_s=1.0 if quick else 2.0)


def _opcua(quick: bool) -> dict[str, Any]:
    from tools.bench.opcua import bench_opcua_disturbance, bench_reads

    return {"reads": bench_reads(seconds=1.0 if quick else 3.0),
            "disturbance": bench_opcua_disturbance(duration_s=3.0 if quick else 10.0)}


def _st(quick: bool) -> dict[str, Any]:
    from tools.bench.st import bench_st_method_call, bench_st_tracker

    result = bench_st_tracker(calls=500 if quick else 2000, rounds=5 if quick else 15)
    result["method_call"] = bench_st_method_call(cycles=100 if quick else 400,
                                                 rounds=5 if quick else 15)
    return result


def _motion(quick: bool) -> dict[str, Any]:
    from tools.bench.motion import bench_motion_axis

    return bench_motion_axis(cycles=2000 if quick else 10000)


def _online_change(quick: bool) -> dict[str, Any]:
    from tools.bench.online_change import bench_online_change

    return bench_online_change(changes=5 if quick else 20)


GROUPS: dict[str, Group] = {
    "runtime": _runtime,
    "estimator": _estimator,
    "canopen": _canopen,
    "modbus": _modbus,
    "fieldbus_mapping": _fieldbus_mapping,
    "capsule": _capsule,
    "drive_buses": _drive_buses,
    "tracking_speed": _tracking_speed,
    "hmi": _hmi,
    "isolation": _isolation,
    "device_modes": _device_modes,
    "opcua": _opcua,
    "st": _st,
    "motion": _motion,
    "online_change": _online_change,
}


def run_bench(quick: bool = False, only: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark groups (all, or ``only``) and print a summary of each.

    Returns
    -------
    dict
        ``machine`` (what it ran on) and one entry per group; a group that failed to run
        holds ``{"error": message}`` instead of stopping the others.
    """
    names = only or list(GROUPS)
    unknown = [n for n in names if n not in GROUPS]
    if unknown:
        from runtime.errors import PlcError

        raise PlcError(f"unknown benchmark group(s) {unknown}; expected some of {list(GROUPS)}")
    import os

    results: dict[str, Any] = {"machine": {
        "python": sys.version.split()[0], "platform": platform.platform(),
        "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }}
    for i, name in enumerate(names, start=1):
        print(f"[{i}/{len(names)}] {name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        try:
            results[name] = GROUPS[name](quick)
        except Exception as err:  # a broken group must not hide the others' figures
            results[name] = {"error": f"{type(err).__name__}: {err}"}
        results[name]["bench_wall_s"] = round(time.perf_counter() - t0, 2)
        _print_group(name, results[name])
    return results


def _print_group(name: str, data: dict[str, Any], indent: str = "  ") -> None:
    print(f"{name}:")
    for line in _flatten(data):
        print(indent + line)


def _flatten(data: Any, prefix: str = "") -> list[str]:
    out: list[str] = []
    if isinstance(data, dict):
        if {"p50", "p99"} <= set(data):
            keys = [k for k in ("p50", "p99", "max") if k in data]
            text = "  ".join(f"{k} {data[k]:.4g}" for k in keys
                             if isinstance(data[k], (int, float)))
            return [f"{prefix}: {text}"]
        for k, v in data.items():
            out.extend(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(data, list):
        if len(data) <= 6:
            out.append(f"{prefix}: {data}")
    else:
        out.append(f"{prefix}: {data}")
    return out
