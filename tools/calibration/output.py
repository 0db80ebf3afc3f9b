"""The CAL.yaml of ``plc calibrate``, its summary lines and its figure."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from function_blocks.acquisition.calibration import HallCalibration, serialize_calibration
from function_blocks.magnetics.array_calibration_fit import ArrayCalibration, ChannelFlag
from runtime.errors import PlcError


def utc_now_iso() -> str:
    """Now, UTC, ISO 8601 to the second (``2026-12-15T13:40:00Z``)."""
    return dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def _r(value: float, digits: int = 6) -> float | None:
    v = float(value)
    return round(v, digits) if np.isfinite(v) else None


def calibration_age_s(created_utc: str, now: dt.datetime | None = None) -> float | None:
    """Seconds since an ISO 8601 UTC time (None when it does not parse)."""
    try:
        made = dt.datetime.fromisoformat(created_utc.replace("Z", "+00:00"))
    except ValueError:
        return None
    if made.tzinfo is None:
        made = made.replace(tzinfo=dt.UTC)
    return ((now or dt.datetime.now(dt.UTC)) - made).total_seconds()


def stamp_calibration_ages(project: Any) -> None:
    """Give every acquisition block the age of its calibration at start (wall clock)."""
    from function_blocks.acquisition.adc import AdcToField

    for spec in project.blocks.values():
        if issubclass(spec.cls, AdcToField):
            age = calibration_age_s(str(spec.params.get("calibration_created_utc", "")))
            if age is not None:
                spec.params["calibration_age_at_start_s"] = max(age, 0.0)


def calibration_age_text(created_utc: str, now: dt.datetime | None = None) -> str:
    """``"2.5 h ago"`` for an ISO 8601 UTC time, or ``"age unknown"``."""
    age_s = calibration_age_s(created_utc, now)
    if age_s is None:
        return "age unknown"
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if abs(age_s) >= size:
            return f"{age_s / size:.1f} {unit} ago"
    return f"{age_s:.0f} s ago"


def calibration_status_lines(project: Any) -> list[str]:
    """One line per acquisition block: the Hall calibration it applies, and its age."""
    from function_blocks.acquisition.adc import AdcToField

    lines = []
    for name, spec in project.blocks.items():
        if not issubclass(spec.cls, AdcToField):
            continue
        p = spec.params
        if not p.get("calibration_enabled", True):
            lines.append(f"{name}: Hall calibration off (calibration_enabled: false)")
        elif p.get("calibration_source"):
            made = str(p.get("calibration_created_utc", ""))
            lines.append(f"{name}: Hall calibration {p['calibration_source']}"
                         + (f", made {made} ({calibration_age_text(made)})" if made else ""))
        elif "gain" in p or "offset_mT" in p:
            lines.append(f"{name}: Hall calibration from the block parameters")
        else:
            lines.append(f"{name}: no Hall calibration (plc calibrate makes one)")
    return lines


def fit_figures(cal: ArrayCalibration, names: tuple[str, ...],
                noise_of_mean_mT: float) -> dict[str, Any]:
    """The fit's figures as plain data for the ``fit:`` mapping of CAL.yaml."""
    p = cal.pose
    s = cal.pose_sigma
    out: dict[str, Any] = {
        "positions": cal.positions,
        "iterations": cal.iterations,
        "scale_constraint": cal.scale.value,
        "residual_rms_mT": _r(cal.residual_rms_mT, 7),
        "noise_of_mean_mT": _r(noise_of_mean_mT, 7),
        "magnet_bed_frame": {
            "x_mm": _r(p.position_mm[0], 4), "y_mm": _r(p.position_mm[1], 4),
            "z_mm": _r(p.position_mm[2], 4), "theta_deg": _r(p.theta_deg, 4),
            "phi_deg": _r(p.phi_deg, 4),
        },
        "magnet_sigma": {"x_mm": _r(s[0], 5), "y_mm": _r(s[1], 5), "z_mm": _r(s[2], 5),
                         "theta_deg": _r(s[3], 5), "phi_deg": _r(s[4], 5)},
        "translation_map": [[_r(v, 8) for v in row] for row in cal.translation_map],
        "translation_map_sigma": [[_r(v, 8) for v in row] for row in cal.translation_map_sigma],
        "moment_scale": _r(cal.moment_scale, 7),
        "moment_scale_sigma": _r(cal.moment_scale_sigma, 7),
        "sensor_gain": [_r(v, 7) for v in cal.sensor_gain],
        "sensor_gain_sigma": [_r(v, 7) for v in cal.sensor_gain_sigma],
        "offset_sigma_mT": [_r(v, 7) for v in cal.offset_sigma_mT],
        "channel_residual_mT": [_r(v, 7) for v in cal.channel_residual_mT],
        "flagged": {names[i]: cal.flags[i].value for i in cal.flagged()},
    }
    return out


def calibration_document(cal: ArrayCalibration, names: tuple[str, ...], project: str,
                         source: str, noise_of_mean_mT: float) -> HallCalibration:
    """The acquisition block's calibration: ``gain = 1 / sensor gain``, offsets in mT.

    DEAD channels keep gain 1 and offset 0 (and stay flagged in ``fit``).
    """
    return HallCalibration(
        gain=cal.gain_correction, offset_mT=cal.offset_mT.copy(),
        created_utc=utc_now_iso(), project=project, source=source,
        fit=fit_figures(cal, names, noise_of_mean_mT))


def write_calibration(path: str, doc: HallCalibration, header: str) -> None:
    """Write CAL.yaml (``kind: hall_calibration``), a ``params_file`` of the ADC block.

    Raises
    ------
    PlcError
        When the file cannot be written.
    """
    text = yaml.safe_dump(serialize_calibration(doc), sort_keys=False, width=100)
    try:
        Path(path).write_text(f"# {header}\n" + text, encoding="utf-8")
    except OSError as err:
        raise PlcError(f"{path}: cannot write the calibration: {err}") from err


def summary_lines(cal: ArrayCalibration, names: tuple[str, ...],
                  noise_of_mean_mT: float) -> list[str]:
    """What ``plc calibrate`` prints after the fit."""
    p, s = cal.pose, cal.pose_sigma
    gains = cal.sensor_gain
    ok = np.array([f is ChannelFlag.OK for f in cal.flags])
    lines = [
        f"fit: {cal.positions} positions, {cal.iterations} iterations, residual "
        f"{cal.residual_rms_mT * 1000:.2f} uT rms (noise of the means "
        f"{noise_of_mean_mT * 1000:.2f} uT)",
        f"magnet (bed frame): x {p.position_mm[0]:.3f} +- {s[0]:.3f}, y {p.position_mm[1]:.3f}"
        f" +- {s[1]:.3f}, z {p.position_mm[2]:.3f} +- {s[2]:.3f} mm, theta "
        f"{p.theta_deg:.2f} +- {s[3]:.2f}, phi {p.phi_deg:.1f} deg",
        f"sensor gains: {100 * (gains[ok].min() - 1):+.3f} .. {100 * (gains[ok].max() - 1):+.3f}"
        f" % (spread {100 * gains[ok].std():.3f} % rms), median sigma "
        f"{100 * float(np.nanmedian(cal.sensor_gain_sigma)):.4f} %; scale "
        f"{cal.scale.value}, moment scale {cal.moment_scale:.5f}",
        "robot FK map (t_true = t + A (t - centre)), A in ppm: "
        + ", ".join(f"{1e6 * v:+.0f}" for v in cal.translation_map.reshape(-1)),
    ]
    for i in cal.flagged():
        lines.append(f"warning: channel {names[i]} is {cal.flags[i].value} (gain "
                     f"{gains[i]:.4f}, residual {cal.channel_residual_mT[i] * 1000:.2f} uT)")
    return lines


def plot_calibration(path: str, cal: ArrayCalibration, names: tuple[str, ...],
                     truth_gain: np.ndarray | None) -> None:
    """Fitted gains with 1-sigma error bars (and the truth when known); residual per channel.

    Raises
    ------
    PlcError
        When the figure cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(names)
    idx = np.arange(n)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    sigma = np.nan_to_num(cal.sensor_gain_sigma)
    ax.errorbar(idx, 100 * (cal.sensor_gain - 1), yerr=100 * sigma, fmt="o", ms=4,
                capsize=3, label="fitted gain (1 sigma)")
    if truth_gain is not None:
        ax.plot(idx, 100 * (truth_gain - 1), "kx", ms=7, label="twin truth")
        err = cal.sensor_gain - truth_gain
        ok = np.array([f is ChannelFlag.OK for f in cal.flags])
        rms = float(np.sqrt(np.mean(err[ok] ** 2)))
        ax.set_title(f"sensor gains: rms error vs truth {100 * rms:.4f} %")
    else:
        ax.set_title("sensor gains")
    for i in cal.flagged():
        ax.annotate(cal.flags[i].value, (i, 100 * (cal.sensor_gain[i] - 1)), fontsize=7,
                    color="red")
    ax.set_ylabel("gain - 1 [%]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax2.bar(idx, 1000 * np.nan_to_num(cal.channel_residual_mT), color="tab:orange")
    ax2.set_ylabel("rms residual [uT]")
    ax2.set_title(f"fit residual per channel ({cal.positions} positions)")
    ax2.set_xticks(idx, list(names), rotation=90, fontsize=7)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    except OSError as err:
        raise PlcError(f"{path}: cannot write the figure: {err}") from err
    finally:
        plt.close(fig)
