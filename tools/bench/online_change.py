"""Online change on the running capsule machine: the switch cycle beside normal cycles.

A copy of ``io_config/`` in a temporary folder is run as ``plc run
capsule_tracking_st.yaml --scenario helical`` on the real clock (simulated devices,
the HMI in its process); while it tracks, the tracking controller's ST code is edited
``changes`` times (a statement added to its body, with a counter of the edits in a new
internal variable) and each edit is applied through ``POST /api/online-change``. The
figures, all from that one run: the switch (the cycle thread's work at the boundary),
the exec time of the first cycle of each new program, and the task's normal exec
p50/p99/max, overruns and watchdog trips from the run report; the tracking RMSE shows
that tracking went on.
"""

from __future__ import annotations

import contextlib
import http.client
import itertools
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "online-change-bench"
_HEADER = "FUNCTION_BLOCK TrackingController\n"


def _edit(source: str, n: int) -> str:
    """The controller with edit ``n``: an internal counter of the edits, stepped by n
    (the same source each time but for n: the same new variable, new code)."""
    body_end = source.index("END_FUNCTION_BLOCK")
    text = source[:body_end] + f"online_edits := online_edits + {n};\n" + source[body_end:]
    return text.replace(_HEADER, _HEADER + "VAR online_edits : DINT; END_VAR\n", 1)


def _request(url: str, body: dict[str, Any] | None = None) -> Any:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method="GET" if data is None else "POST")
    req.add_header("Authorization", f"Bearer {TOKEN}")
    req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=150) as response:
            return json.loads(response.read().decode())
    except urllib.error.HTTPError as err:
        with err:
            return json.loads(err.read().decode())


def bench_online_change(changes: int = 10, settle_s: float = 0.4) -> dict[str, Any]:
    """Run the capsule machine, apply ``changes`` ST edits, return the figures."""
    with tempfile.TemporaryDirectory(prefix="plc-online-bench-") as tmp:
        folder = Path(tmp) / "io_config"
        shutil.copytree(ROOT / "io_config", folder,
                        ignore=shutil.ignore_patterns("__pycache__"))
        st_file = folder / "st_logic" / "tracking_controller.st"
        original = st_file.read_text()
        report_file = Path(tmp) / "report.json"
        env = {**os.environ, "PLC_HMI_TOKEN": TOKEN}
        process = subprocess.Popen(
            [sys.executable, "-m", "tools.cli", "run", str(folder / "capsule_tracking_st.yaml"),
             "--scenario", "helical", "--hmi", "127.0.0.1:0", "--quiet",
             "--report", str(report_file)],
            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.extend(process.stderr or []),
                                  name="bench-plc-run")
        reader.start()
        records: list[dict[str, Any]] = []
        starts: list[float] = []
        samples: list[tuple[float, int]] = []
        stop = threading.Event()
        poller: threading.Thread | None = None
        try:
            url = _wait_url(lines, process)
            _wait_cycles(url, 200)
            poller = threading.Thread(target=_poll_overruns, args=(url, samples, stop),
                                      name="bench-overruns")
            poller.start()
            for n in range(1, changes + 1):
                if process.poll() is not None:
                    break  # the scenario ended: the figures cover the changes made
                st_file.write_text(_edit(original, n))
                starts.append(time.monotonic())
                try:
                    records.append(_request(url + "api/online-change", {"user": "bench"}))
                except (OSError, http.client.HTTPException):
                    break  # the scenario ended during the request (its start stays)
                time.sleep(settle_s)
            # The whole scenario, with or without changes: the runs compare.
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(120)
        finally:
            stop.set()
            if poller is not None:
                poller.join(10)
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
            process.wait(120)
            reader.join(10)
            if process.stdout is not None:
                process.stdout.close()
        report = json.loads(report_file.read_text()) if report_file.exists() else {}
    figures = _figures(records, report, lines)
    figures["overruns_by_phase"] = _overruns_by_phase(records, starts, samples, settle_s)
    return figures


def _poll_overruns(url: str, samples: list[tuple[float, int]], stop: threading.Event
                   ) -> None:
    """(monotonic time, the first task's overrun count) every 0.1 s until ``stop``."""
    while not stop.wait(0.1):
        try:
            tasks = _request(url + "api/status").get("tasks", {})
        except (OSError, http.client.HTTPException, ValueError):
            return  # the run ended
        if tasks:
            samples.append((time.monotonic(), int(next(iter(tasks.values()))["overruns"])))


def _overruns_by_phase(records: list[dict[str, Any]], starts: list[float],
                       samples: list[tuple[float, int]], settle_s: float) -> dict[str, int]:
    """The overruns seen (0.1 s samples of ``/api/status``, which lags the PLC by up to
    its snapshot interval) while the child process compiled, while the PLC's process
    prepared, during a request the run's end cut short, from then to the next change's
    request (the switch and its settling), and before the first change."""
    phases = {"before_changes": 0, "child_process": 0, "plc_process": 0,
              "unanswered_request": 0, "after": 0}
    windows: list[tuple[float, float, str]] = []
    for i, start in enumerate(starts):
        if i >= len(records):  # the run ended during it (in its child process, mostly)
            windows.append((start, float("inf"), "unanswered_request"))
            continue
        prepare = records[i].get("prepare", {})
        child = float(prepare.get("child_s") or 0.0)
        wall = float(prepare.get("wall_s") or child)
        windows += [(start, start + child, "child_process"),
                    (start + child, start + wall, "plc_process")]
    for (t0, n0), (t1, n1) in itertools.pairwise(samples):
        if n1 <= n0:
            continue
        phase = "after" if starts and t1 > starts[0] else "before_changes"
        for a, b, name in windows:
            # The sample interval overlaps the window (the snapshot lags up to 0.1 s).
            if t1 >= a and t0 <= b + 0.1:
                phase = name
                break
        phases[phase] += n1 - n0
    return phases


def _wait_url(lines: list[str], process: subprocess.Popen[str]) -> str:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        found = re.search(r"HMI at (\S+?)#token=", "".join(lines))
        if found:
            return found.group(1)
        time.sleep(0.1)
    raise RuntimeError("plc run did not start its HMI: " + "".join(lines)[-2000:])


def _wait_cycles(url: str, cycles: int) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if int(_request(url + "api/status").get("cycles", 0)) >= cycles:
            return
        time.sleep(0.1)
    raise RuntimeError("the PLC did not cycle")


def _figures(records: list[dict[str, Any]], report: dict[str, Any], lines: list[str]
             ) -> dict[str, Any]:
    applied = [r for r in records if r.get("outcome") == "applied"]
    # The controller's task (the project's first): its cycles beside its switch cycles.
    tasks: dict[str, dict[str, Any]] = report.get("tasks", {})
    name, task = next(iter(tasks.items()), ("", {}))
    pairs = [(r["switch"]["switch_ms"], r["switch"]["first_cycle_exec_ms"][name])
             for r in applied if name in r["switch"]["first_cycle_exec_ms"]]
    switch = [s for s, _ in pairs]
    first = [f for _, f in pairs]
    p50 = task.get("exec_ms", {}).get("p50")
    return {
        "changes": len(records),
        "applied": len(applied),
        "outcomes": sorted({str(r.get("outcome")) for r in records}),
        "switch_ms": {"median": _r(statistics.median(switch)) if switch else None,
                      "max": _r(max(switch)) if switch else None},
        "first_cycle_exec_ms": {"median": _r(statistics.median(first)) if first else None,
                                "max": _r(max(first)) if first else None},
        "task": name,
        "switch_cycle_max_ms": _r(max(s + f for s, f in pairs)) if pairs else None,
        "switch_cycle_minus_normal_p50_ms": _r(max(s + f for s, f in pairs) - p50)
        if pairs and p50 else None,
        "prepare_wall_s": [r.get("prepare", {}).get("wall_s") for r in records],
        "prepare_child_s": [r.get("prepare", {}).get("child_s") for r in records],
        "prepare_in_plc_process_s": [r.get("prepare", {}).get("in_plc_process_s")
                                     for r in records],
        "prepare_in_plc_process_cpu_s": [r.get("prepare", {}).get("in_plc_process_cpu_s")
                                         for r in records],
        "prepare_steps_s": [r.get("prepare", {}).get("steps_s") for r in records],
        "longest_unchecked_ms": [r.get("prepare", {}).get("longest_unchecked_ms")
                                 for r in records],
        "loaded_in": sorted({str(r.get("prepare", {}).get("loaded_in"))
                             for r in records if "prepare" in r}),
        "normal_exec_ms": {k: task.get("exec_ms", {}).get(k) for k in ("p50", "p99", "max")},
        "interval_ms": task.get("interval_ms"),
        "overruns": task.get("overruns"),
        # Cycles not run at all because the cycle thread woke a whole interval late
        # (counted as overruns too): the process was not scheduled, or waited for the
        # interpreter lock.
        "skipped": task.get("skipped"),
        "lateness_ms": {k: task.get("lateness_ms", {}).get(k) for k in ("p50", "p99", "max")},
        "watchdog_trips": task.get("watchdog_trips"),
        "error_faults": [f"{f['source']}: {f['code']}" for f in report.get("faults", [])
                         if f.get("severity") == "ERROR"],
        "tracking": report.get("tracking", {}).get("rmse_mm"),
        "plc_state": report.get("plc_state"),
        "stderr_tail": "".join(lines)[-500:] if not report else "",
    }


def _r(value: float) -> float:
    return round(value, 4)


if __name__ == "__main__":
    print(json.dumps(bench_online_change(int(sys.argv[1]) if len(sys.argv) > 1 else 10),
                     indent=2))
