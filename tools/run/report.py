"""The run report (``plc run --report FILE.json``) and the end-of-run summary."""

from __future__ import annotations

from typing import Any

from runtime.plc import Plc


def base_report(plc: Plc, duration_s: float, wall_s: float) -> dict[str, Any]:
    """The keys every run report has (README, "The main job": the report).

    Parameters
    ----------
    plc
        The PLC after its run.
    duration_s
        PLC clock time covered (s).
    wall_s
        Real time the run took (s).
    """
    status = plc.status()
    tasks: dict[str, Any] = {}
    for name, t in status["tasks"].items():
        tasks[name] = {
            "interval_ms": t["interval_ms"],
            "cycles": t["cycles"],
            "exec_ms": {k: t["exec_ms"].get(k) for k in ("p50", "p99", "max", "mean")},
            "lateness_ms": {k: t["lateness_ms"].get(k) for k in ("p50", "p99", "max")},
            "overruns": t["overruns"],
            "skipped": t["skipped"],
            "watchdog_trips": t["watchdog_trips"],
        }
    return {
        "duration_s": round(duration_s, 6),
        "wall_s": round(wall_s, 3),
        "speedup": round(duration_s / wall_s, 2) if wall_s > 0 else None,
        "virtual_time": plc.clock.is_virtual,
        "cycles": status["cycles"],
        "plc_state": status["plc_state"],
        "faults": [f.as_dict() for f in plc.faults],
        "tasks": tasks,
        "devices": status["devices"],
        "realtime": status["realtime"],
        "forces": plc.forces.report(),
        **({"retain": status["retain"]} if "retain" in status else {}),
    }


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A short human summary of a report."""
    lines = [
        f"PLC {report['plc_state']} after {report['duration_s']:.2f} s "
        f"({'virtual' if report['virtual_time'] else 'real'} time, "
        f"{report['wall_s']:.2f} s wall), {len(report['faults'])} fault(s)",
        f"{'task':<12}{'cycles':>8}{'exec p50':>10}{'p99':>8}{'max':>8}"
        f"{'late p99':>10}{'overruns':>10}",
    ]
    for name, t in report["tasks"].items():
        e, la = t["exec_ms"], t["lateness_ms"]
        lines.append(f"{name:<12}{t['cycles']:>8}{_ms(e['p50']):>10}{_ms(e['p99']):>8}"
                     f"{_ms(e['max']):>8}{_ms(la['p99']):>10}{t['overruns']:>10}")
    forces = report.get("forces", {})
    if forces.get("events"):
        active = [f["name"] for f in forces.get("active", [])]
        lines.append(f"forces: {len(forces['events'])} force/release event(s); "
                     + (f"still forced at the end: {', '.join(active)}" if active
                        else "none active at the end"))
    online = report.get("online_changes")
    if online:
        outcomes = [c["outcome"] for c in online["changes"]]
        switches = [c["switch"]["switch_ms"] for c in online["changes"] if "switch" in c]
        lines.append(f"online changes: {online['applied']} applied of {len(outcomes)} "
                     f"asked" + (f", switch max {max(switches):.3f} ms" if switches else "")
                     + "".join(f", {outcomes.count(o)} {o}" for o in ("refused", "invalid",
                                                                       "failed")
                               if o in outcomes))
    for f in report["faults"][:10]:
        lines.append(f"fault: {f['source']}: {f['code']}: {f['message']} "
                     f"(t={f['time_s']:.3f} s, {f['severity']})")
    if len(report["faults"]) > 10:
        lines.append(f"... and {len(report['faults']) - 10} more faults (see the report)")
    lost = report.get("simulation_lost")
    if lost:
        lines.append(f"simulated devices lost at t={lost['time_s']:.3f} s ({lost['reason']}): "
                     "the scores cover the run before")
    for key in ("localization", "tracking"):
        if key in report:
            lines.extend(_accuracy_lines(key, report[key], report.get("paper", {})))
    return lines


def _accuracy_lines(key: str, part: dict[str, Any], paper: dict[str, Any]) -> list[str]:
    out = []
    ref = paper.get(key, {})
    for group in ("rmse_mm", "rmse_deg"):
        if group in part:
            unit = "mm" if group.endswith("mm") else "deg"
            vals = "  ".join(
                f"{axis} {v:.3f}" + (f" (paper {ref[group][axis]:.2f})"
                                     if group in ref and axis in ref[group] else "")
                for axis, v in part[group].items() if v is not None
            )
            out.append(f"{key} RMSE [{unit}]: {vals}")
    return out


def _ms(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"
