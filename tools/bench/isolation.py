"""``plc bench --only isolation``: does anything else on the machine stall the cycle?

The capsule project runs its real-time main job on the simulated machine (intestine
path) once per case, each for ``duration_s`` after a ``warmup_s`` that is not counted:

``baseline``
    No HMI, nothing else.
``chromium``
    The HMI (in its own process, as ``plc run`` starts it) open in a headless
    Chromium, itself in another process.
``websocket_50``
    The HMI with 50 WebSocket clients following ``/api/stream`` and decoding every
    message, from another process.
``cpu_hog``
    No HMI; one busy process at normal priority per core.

Each case gives the main task's exec and lateness p50/p99/max (ms), overruns,
watchdog trips, faults (in the counted window and in the warm-up) and what real-time
scheduling was granted. Beside them: the cycle's cost of publishing one snapshot into
shared memory (serialize + one copy, us) and the switch-interval sweep behind
:data:`runtime.realtime.SWITCH_INTERVAL_MS`.

Every load runs in a process of its own, so the benchmark's own Python never shares
the PLC's interpreter lock with it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from enum import Enum
from pathlib import Path
from typing import Any

from io_config.builder import build_plc, make_clock
from runtime.errors import DriverError
from tools.bench.hmi import CAPSULE, WATCHDOG_WARN
from tools.bench.window import KEYS, measure_window, simulated_plc
from tools.run.project_loading import load

LOAD_READY_TIMEOUT_S = 60.0
OPEN_ATTEMPTS = 3
STREAM_CLIENTS = 50
TOKEN = "bench-isolation"


class Case(Enum):
    """One disturbance of the main job."""

    BASELINE = "baseline"
    CHROMIUM = "chromium"
    WEBSOCKET_50 = "websocket_50"
    CPU_HOG = "cpu_hog"


# -- loads, each the target of a process of its own ---------------------------------------


def _chromium_load(url: str, ready: Any, stop: Any, out: Any) -> None:
    """A headless Chromium showing the HMI until ``stop``; puts its message count."""
    from playwright.sync_api import sync_playwright

    from tools.compliance.chromium import launch_chromium

    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = browser.new_page(viewport={"width": 1600, "height": 1250})
            page.goto(url)
            page.wait_for_function("() => window.hmi && window.hmi.messages > 0",
                                   timeout=LOAD_READY_TIMEOUT_S * 1e3)
            ready.set()
            while not stop.wait(0.2):
                pass
            out.put(int(page.evaluate("() => window.hmi.messages")))
        finally:
            browser.close()


def _websocket_load(url: str, clients: int, ready: Any, stop: Any, out: Any) -> None:
    """``clients`` WebSocket readers of ``/api/stream`` until ``stop``; puts their total."""
    import asyncio
    import json

    import aiohttp

    async def body() -> int:
        counts = [0] * clients
        async with aiohttp.ClientSession() as session:
            sockets = [await session.ws_connect(url) for _ in range(clients)]

            async def follow(i: int, ws: aiohttp.ClientWebSocketResponse) -> None:
                async for msg in ws:
                    if msg.type != aiohttp.WSMsgType.TEXT:
                        return
                    json.loads(msg.data)  # what a page does with each message
                    counts[i] += 1

            tasks = [asyncio.create_task(follow(i, ws)) for i, ws in enumerate(sockets)]
            while min(counts) == 0:
                await asyncio.sleep(0.05)
            ready.set()
            while not stop.is_set():
                await asyncio.sleep(0.1)
            for ws in sockets:
                await ws.close()
            await asyncio.gather(*tasks, return_exceptions=True)
        return sum(counts)

    out.put(asyncio.run(body()))


def _cpu_hog(ready: Any, stop: Any, out: Any) -> None:
    """Busy Python at normal priority until ``stop``; puts its loop count."""
    ready.set()
    loops = 0
    while not stop.is_set():
        for _ in range(20000):
            pass
        loops += 1
    out.put(loops)


@contextlib.contextmanager
def _loads(target: Callable[..., None], args: tuple[Any, ...], count: int
           ) -> Iterator[Callable[[], list[Any]]]:
    """``count`` processes running ``target(*args, ready, stop, out)``; yields a collector."""
    ctx = multiprocessing.get_context("spawn")
    stop = ctx.Event()
    out = ctx.Queue()
    readies = [ctx.Event() for _ in range(count)]
    procs = [ctx.Process(target=target, args=(*args, ready, stop, out), daemon=True,
                         name=f"bench-load-{i}") for i, ready in enumerate(readies)]
    for p in procs:
        p.start()
    results: list[Any] = []
    try:
        deadline = time.monotonic() + LOAD_READY_TIMEOUT_S
        for ready, p in zip(readies, procs, strict=True):
            while not ready.wait(0.2):
                if not p.is_alive() or time.monotonic() > deadline:
                    raise RuntimeError(f"the load {target.__name__} did not start "
                                       f"(exit code {p.exitcode})")

        def collect() -> list[Any]:
            stop.set()
            while len(results) < count:
                try:
                    results.append(out.get(timeout=30.0))
                except Exception:
                    break
            return results

        yield collect
    finally:
        stop.set()
        for p in procs:
            p.join(30.0)
            if p.is_alive():
                p.terminate()
                p.join(5.0)


# -- one case -------------------------------------------------------------------------


def run_case(case: Case, duration_s: float, warmup_s: float, scenario: str,
              config: Path, overrides: list[str]) -> dict[str, Any]:
    from hmi.comm.host import CommProcessHost
    from hmi.comm.server_spec import ServerSpec
    from tools.compliance.chromium import chromium_available

    if case is Case.CHROMIUM and not chromium_available():
        return {"skipped": "Chromium or Playwright missing"}
    out: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        project, plc = stack.enter_context(simulated_plc(
            str(config), [*overrides, f"hmi.max_clients={STREAM_CLIENTS + 10}"], scenario))
        collect: Callable[[], list[Any]] | None = None
        host: CommProcessHost | None = None
        if case in (Case.CHROMIUM, Case.WEBSOCKET_50):
            host = CommProcessHost(plc, [ServerSpec("hmi", "hmi.web.server:HmiServer", {
                "layout": project.section("hmi"), "port": 0, "token": TOKEN})], name="hmi")
            host.start()
            stack.callback(host.stop)
            url = str(host.info["hmi"]["url"])
            if case is Case.CHROMIUM:
                collect = stack.enter_context(
                    _loads(_chromium_load, (f"{url}#token={TOKEN}",), 1))
            else:
                collect = stack.enter_context(
                    _loads(_websocket_load, (f"{url}api/stream", STREAM_CLIENTS), 1))
        elif case is Case.CPU_HOG:
            collect = stack.enter_context(_loads(_cpu_hog, (), os.cpu_count() or 1))
        # Opened only now: an opened PLC that does not cycle while a load starts would
        # starve the drives of SYNC and make them fault before the first cycle.
        # On a loaded machine the in-process simulators may miss the very first
        # exchange; the retries are reported, not hidden.
        for attempt in range(1, OPEN_ATTEMPTS + 1):
            try:
                plc.open()
                break
            except DriverError:
                if attempt == OPEN_ATTEMPTS:
                    raise
                time.sleep(1.0)
        out = {"open_attempts": attempt, **measure_window(plc, warmup_s, duration_s),
               "realtime": {k: v for k, v in plc.realtime_report.as_dict().items()
                            if k != "messages"}}
        if collect is not None:
            out["load_result"] = collect()
        if host is not None:
            out["hmi_process_restarts"] = host.restarts
    return out


# -- the cost of one publication ------------------------------------------------------------


def snapshot_publish_cost(config: Path = CAPSULE, repeats: int = 300) -> dict[str, Any]:
    """Time of the cycle's snapshot publication into shared memory (us), capsule project.

    ``make_us`` is building the snapshot (done with or without the HMI process);
    ``publish_us`` the extra cost of the HMI process: one serialization and one copy.
    """
    from runtime.snapshot_channel import SnapshotWriter, capacity_for
    from runtime.stats import RunningStats

    project = load(str(config), [])
    clock = make_clock(project, virtual=True)
    plc = build_plc(project, clock)
    snapshot = plc.make_snapshot()
    writer = SnapshotWriter(capacity_for(snapshot))
    make, publish = RunningStats(), RunningStats()
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            snapshot = plc.make_snapshot()
            t1 = time.perf_counter()
            writer.publish(snapshot)
            t2 = time.perf_counter()
            make.add((t1 - t0) * 1e3)
            publish.add((t2 - t1) * 1e3)
    finally:
        writer.close()
    return {
        "variables": len(snapshot[2]),
        "bytes": writer.last_bytes,
        "make_us": {k: round(float(make.as_dict()[k]) * 1e3, 2) for k in KEYS},
        "publish_us": {k: round(float(publish.as_dict()[k]) * 1e3, 2) for k in KEYS},
    }


# -- the switch interval ------------------------------------------------------------------


def switch_interval_sweep(intervals_ms: tuple[float, ...] = (0.2, 0.5, 1.0, 2.0, 5.0),
                          cycles: int = 100, period_s: float = 0.01,
                          work_s: float = 0.0005) -> dict[str, Any]:
    """Lateness of a periodic thread beside one busy Python thread, per switch interval.

    The periodic thread runs under SCHED_FIFO when granted (as the cycle does); the
    busy thread's loop rate is the cost side (more hand-overs, less of its work).
    """
    previous = sys.getswitchinterval()
    rows: dict[str, Any] = {}
    try:
        for interval in intervals_ms:
            sys.setswitchinterval(interval * 1e-3)
            rows[f"{interval:g}_ms"] = _one_interval(cycles, period_s, work_s)
    finally:
        sys.setswitchinterval(previous)
    return rows


def _one_interval(cycles: int, period_s: float, work_s: float) -> dict[str, Any]:
    from runtime.stats import RunningStats

    stop = threading.Event()
    loops = [0]

    def busy() -> None:
        while not stop.is_set():
            for _ in range(2000):
                pass
            loops[0] += 1

    lateness = RunningStats()
    fifo = [False]

    def periodic() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
            fifo[0] = True
        except (OSError, AttributeError):
            pass
        perf = time.perf_counter
        deadline = perf()
        for _ in range(cycles):
            deadline += period_s
            while (left := deadline - perf()) > 0:
                time.sleep(left if left > 2e-4 else 0)
            lateness.add((perf() - deadline) * 1e3)
            end = perf() + work_s
            while perf() < end:
                pass

    hog = threading.Thread(target=busy, name="bench-busy", daemon=True)
    cycle = threading.Thread(target=periodic, name="bench-periodic", daemon=True)
    hog.start()
    t0 = time.perf_counter()
    cycle.start()
    cycle.join()
    wall = time.perf_counter() - t0
    stop.set()
    hog.join()
    stats = lateness.as_dict()
    return {"sched_fifo": fifo[0],
            "lateness_ms": {k: round(float(stats[k]), 3) for k in KEYS},
            "busy_loops_per_s": round(loops[0] / wall)}


# -- the group ---------------------------------------------------------------------------


def bench_isolation(duration_s: float = 10.0, warmup_s: float = 2.0,
                    scenario: str = "intestine", config: Path = CAPSULE,
                    overrides: tuple[str, ...] = (WATCHDOG_WARN,),
                    cases: tuple[Case, ...] = tuple(Case)) -> dict[str, Any]:
    """Every case of the module docstring, the publish cost and the switch sweep.

    Returns
    -------
    dict
        ``{"duration_s", "warmup_s", "scenario", "cpus", "cases": {case: RUN},
        "difference_vs_baseline": {case: {"exec_ms": {p50, p99, max}, "lateness_ms":
        {...}}}, "snapshot_publish": {...}, "switch_interval": {...}}``; RUN as
        documented in :func:`run_case`, times in ms.
    """
    results: dict[str, Any] = {}
    for case in cases:
        print(f"  isolation: {case.value} ...", file=sys.stderr, flush=True)
        try:
            results[case.value] = run_case(case, duration_s, warmup_s, scenario, config,
                                            list(overrides))
        except Exception as err:  # one broken case must not hide the others
            results[case.value] = {"error": f"{type(err).__name__}: {err}"}
    base = results.get(Case.BASELINE.value, {})
    difference: dict[str, Any] = {}
    for name, run in results.items():
        if name == Case.BASELINE.value or "exec_ms" not in run or "exec_ms" not in base:
            continue
        difference[name] = {
            group: {k: round(run[group][k] - base[group][k], 3) for k in KEYS}
            for group in ("exec_ms", "lateness_ms")}
    return {
        "duration_s": duration_s,
        "warmup_s": warmup_s,
        "scenario": scenario,
        "cpus": os.cpu_count(),
        "cases": results,
        "difference_vs_baseline": difference,
        "snapshot_publish": snapshot_publish_cost(config),
        "switch_interval": switch_interval_sweep(),
    }


if __name__ == "__main__":
    import json
    import logging

    for _name in ("pymodbus", "can", "canopen"):
        logging.getLogger(_name).setLevel(logging.CRITICAL)
    print(json.dumps(bench_isolation(duration_s=3.0, warmup_s=1.0), indent=2))
