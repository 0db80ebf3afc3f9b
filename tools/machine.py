"""The simulated machine: drive and ADC simulators plus the physics twin, in-process.

Started from a project's ``simulation:`` section by ``plc run``, ``plc check-cycle`` and
the benchmarks. The simulators are the same wire-level devices a user can run as their
own processes (``plc sim ...``): the PLC reaches them only through its drivers.

Co-simulation order in one cycle of the capsule task (reproducible on the virtual
clock, because the CANopen driver first waits for the TPDOs owed for the last SYNC):

1. input hook: read the simulated drives' true motor positions (after the last
   SYNC, i.e. at this cycle's time), step the twin to ``now`` (true EE from the true
   geometry, magnet on the scenario path, exact field, standard error model) and load
   the resulting counts into the simulated Modbus module;
2. the drivers latch: TPDOs (positions) and the Modbus read (those counts), so the
   field sample and the drive feedback describe the same instant;
3. the blocks run; a cycle observer records truth and estimates for the report.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from io_config.builder import build_plc
from io_config.project import Project
from runtime.clock import Clock
from runtime.errors import ConfigError
from runtime.plc import Plc
from runtime.task import Task

PAPER = {
    "helical": {"localization": {"rmse_mm": {"x": 0.9531, "y": 0.8495, "z": 1.1382}}},
    "rotation": {"localization": {"rmse_deg": {"theta": 1.1449, "phi": 1.0408}}},
    "jig": {"tracking": {"rmse_mm": {"x": 2.92, "y": 1.72, "z": 1.16}}},
    "intestine": {"tracking": {"rmse_mm": {"x": 2.24, "y": 2.60}}},
    "static": {},
    "resting": {},
}
"""Table 1 and section 3.3 of Kim et al. 2020."""

PHI_MIN_THETA_DEG = 5.0
"""phi is scored only on samples whose true theta is at least this (deg)."""

VIRTUAL_TIMEOUT_MS = 500.0
"""Modbus timeout of the simulated devices on the virtual clock (wall ms)."""

WARMUP_S = 0.5
"""Samples in the first half second (cold start, filter settling) are not scored."""


class DriveSimulator(Protocol):
    """What the machine needs of a simulated drive set (CANopen or Modbus)."""

    def start(self) -> object: ...
    def stop(self) -> None: ...
    def positions_counts(self) -> np.ndarray: ...


@dataclass
class _Record:
    """Per-cycle samples for the report (plain lists: cheap appends on the cycle)."""

    t: list[float] = field(default_factory=list)
    scored: list[bool] = field(default_factory=list)
    true_array: list[tuple[float, float, float]] = field(default_factory=list)
    true_angles: list[tuple[float, float]] = field(default_factory=list)
    true_global: list[tuple[float, float, float]] = field(default_factory=list)
    true_ee: list[tuple[float, float]] = field(default_factory=list)
    est_array: list[tuple[float, float, float]] = field(default_factory=list)
    est_angles: list[tuple[float, float]] = field(default_factory=list)
    est_ok: list[bool] = field(default_factory=list)
    est_global: list[tuple[float, float, float]] = field(default_factory=list)
    ee: list[tuple[float, float]] = field(default_factory=list)


class SimulatedMachine:
    """Simulators and twin wired to one project (see :meth:`from_project`).

    Parameters
    ----------
    project
        The validated project; its device settings are adjusted to reach the
        simulators (Modbus port chosen at start).
    scenario
        Scenario name; None takes the ``simulation.scenario`` of the project.
    clock
        The PLC's clock (the twin's time is the PLC's time).
    """

    def __init__(self, project: Project, scenario: str | None, clock: Clock) -> None:
        from tools.twin.error_model import ErrorModel
        from tools.twin.magnet_field import CylinderMagnet
        from tools.twin.plant import PhysicsTwin
        from tools.twin.scenarios import build_scenario

        self.project = project
        self.clock = clock
        self.sim = project.section("simulation")
        self.scenario_name = scenario or str(self.sim.get("scenario", "static"))
        self.axis_block = self._block_name("axis_block", "CdprMotionAxis")
        self.estimator_block = self._block_name("estimator_block", "LmPoseEstimator")
        self.tracking_block = self._block_name("tracking_block", "TrackingController")
        self.geometry = geometry = self._geometry()
        speed = self.sim.get("intestine_speed_mm_s")
        try:
            self.plan = build_scenario(self.scenario_name, centre_xy_mm=geometry.home_xy_mm,
                                       speed_mm_s=speed, seed=int(self.sim.get("seed", 1)),
                                       static_height_mm=float(
                                           self.sim.get("static_height_mm", 40.0)))
        except ValueError as err:
            raise ConfigError([f"--scenario:1:1: scenario: {err}"]) from None
        magnet = self.sim.get("magnet", {})
        em = dict(self.sim.get("error_model", {}))
        name = str(em.pop("name", "standard"))
        overrides = {_ERROR_KEYS[k]: (v / 100.0 if k.endswith("_pct") else v)
                     for k, v in em.items() if k in _ERROR_KEYS}
        array = self._array()
        self.twin = PhysicsTwin(
            geometry,
            CylinderMagnet(float(magnet.get("diameter_mm", 20.0)),
                           float(magnet.get("height_mm", 10.0)),
                           float(magnet.get("remanence_T", 1.32))),
            array, self.plan, ErrorModel.named(name, **overrides), int(self.sim.get("seed", 1)))
        self.adc_name = str(self.sim.get("adc_device", "adc"))
        if self.adc_name not in project.devices:
            raise ConfigError([f"{project.path}:1:1: simulation.adc_device: expected one of "
                               f"the devices {sorted(project.devices)}, found {self.adc_name!r}"])
        self.drive_names = list(self.sim.get("drive_devices") or
                                [n for n, d in project.devices.items()
                                 if d.driver.kind in ("canopen", "modbus_drives")])
        self.adc_sim: Any = None
        self.drive_sims: list[DriveSimulator] = []
        self._stepped: list[Any] = []  # simulators advanced by the harness, not by SYNC
        self._last_step_s: float | None = None
        self.record = _Record()
        self.plc: Plc | None = None
        self.threads: list[threading.Thread] = []
        """The simulators' threads (known once :meth:`start` returned)."""
        self._vars: dict[str, Any] = {}

    @classmethod
    def from_project(cls, project: Project, scenario: str | None, clock: Clock,
                     force: bool = False) -> SimulatedMachine | None:
        """The machine for a project with an enabled ``simulation:`` section, else None.

        ``force`` builds it from the defaults even without that section (a simulator
        serving a hardware project: ``plc sim adc`` on ``capsule_tracking_hw.yaml``).
        """
        sim = project.section("simulation")
        if not force and (not sim or not sim.get("enabled", True)):
            return None
        return cls(project, scenario, clock)

    # -- set-up -----------------------------------------------------------------

    def _block_name(self, key: str, class_name: str) -> str:
        name = self.sim.get(key)
        if name is None:
            found = [b for b, spec in self.project.blocks.items()
                     if spec.cls.__name__ == class_name]
            if not found:
                raise ConfigError([f"{self.project.path}:1:1: simulation.{key}: the project "
                                   f"has no {class_name} block"])
            return found[0]
        if name not in self.project.blocks:
            raise ConfigError([f"{self.project.path}:1:1: simulation.{key}: expected one of "
                               f"the blocks {sorted(self.project.blocks)}, found {name!r}"])
        return str(name)

    def _geometry(self) -> Any:
        spec = self.project.blocks[self.axis_block]
        return spec.cls(spec.name, spec.params, spec.shapes).geometry  # type: ignore[attr-defined]

    def _array(self) -> Any:
        from tools.twin.hall_array import HallArray

        p = self.project.blocks[self.estimator_block].params
        return HallArray(int(p.get("cols", 5)), int(p.get("rows", 5)),
                         float(p.get("pitch_mm", 8.0)))

    def scenario_duration_s(self) -> float:
        """Duration of the selected scenario (s)."""
        return float(self.plan.duration_s)

    def start(self) -> None:
        """Start the simulators before the PLC opens its devices."""
        before = set(threading.enumerate())
        try:
            self._start()
        finally:
            self.threads = [t for t in threading.enumerate() if t not in before]

    def _start(self) -> None:
        from tools.sim.modbus_adc import SimulatedAdcModule

        if self.clock.is_virtual:
            self._relax_timeouts()
        adc_dev = self.project.devices[self.adc_name]
        self.adc_sim = SimulatedAdcModule(adc_dev.settings, "127.0.0.1", 0, self.adc_name)
        port = self.adc_sim.start()
        adc_dev.settings["host"] = "127.0.0.1"
        adc_dev.settings["port"] = port
        self.adc_sim.set_counts(self.twin.adc_counts())
        for name in self.drive_names:
            dev = self.project.devices[name]
            sim: DriveSimulator
            if dev.driver.kind == "canopen":
                from tools.sim.canopen_drive import SimulatedCanopenDrives

                sim = SimulatedCanopenDrives.from_settings(dev.settings)
            elif dev.driver.kind == "modbus_drives":
                from tools.sim.modbus_drive import SimulatedModbusDrives

                modbus = SimulatedModbusDrives(dev.settings, "127.0.0.1", 0, name=name)
                modbus.start()
                dev.settings.update(modbus.master_settings())
                self._stepped.append(modbus)
                self.drive_sims.append(modbus)
                continue
            else:
                raise ConfigError([f"{self.project.path}:1:1: simulation.drive_devices: "
                                   f"{name!r} uses driver {dev.driver.kind!r}, which has "
                                   "no simulator"])
            sim.start()
            self.drive_sims.append(sim)

    def _relax_timeouts(self) -> None:
        """On the virtual clock the simulators share this process's interpreter, so an
        answer may take longer in wall time than a real device's would; a wall-clock
        timeout then would make the run depend on the host's load. Every Modbus
        timeout becomes generous (the PLC clock does not move while it waits)."""
        for dev in self.project.devices.values():
            if "timeout_ms" in dev.settings:
                dev.settings["timeout_ms"] = max(float(dev.settings["timeout_ms"]),
                                                 VIRTUAL_TIMEOUT_MS)

    def attach(self, plc: Plc, capture_baseline: bool = True) -> None:
        """Hook the twin into the PLC's cycle and take the baseline without the magnet.

        ``capture_baseline=False`` leaves the ADC block's baseline as configured (for
        ``plc baseline``, which captures it through the block itself).
        """
        self.plc = plc
        # The simulators stand in for devices with processors of their own: on the real
        # clock they are scheduled like the cycle, so that a busy host starves neither
        # them nor, through the interpreter lock they hold, the cycle.
        plc.add_realtime_threads(self.threads)
        adc_task = self._task_of_device(plc, self.adc_name)
        adc_task.input_hooks.append(self._step)
        adc_task.cycle_observers.append(self._observe)
        for name in ("sim.true_x_mm", "sim.true_y_mm", "sim.true_z_mm",
                     "sim.true_ee_x_mm", "sim.true_ee_y_mm"):
            if name in plc.image:
                self._vars[name] = plc.image[name]
        from function_blocks.magnetics.lm_block import LmPoseEstimator
        from function_blocks.tracking.controller import TrackingController

        blocks = {b.name: b for b in plc.blocks()}
        est, trk = blocks[self.estimator_block], blocks[self.tracking_block]
        # A tracker written in Structured Text is another class with the same ports.
        trk_ok = isinstance(trk, TrackingController) or set(
            TrackingController.ports_of("output")) <= set(type(trk).ports_of("output"))
        if not isinstance(est, LmPoseEstimator) or not trk_ok:
            raise ConfigError([f"{self.project.path}:1:1: simulation: the estimator and "
                               "tracking blocks must be LmPoseEstimator and "
                               "TrackingController (or a block with its outputs)"])
        self._est = est
        self._trk: Any = trk  # the Python TrackingController or an ST block with its ports
        names = self.sim.get("global_estimate")
        self._global = [plc.image[n] for n in names] if names else None
        names = self.sim.get("orientation_estimate")
        self._angles = [plc.image[n] for n in names] if names else None
        if capture_baseline:
            self._capture_baseline(blocks)
        if self.plan.ee_mode.value == "fixed":
            for v in plc.image:
                if v.name == "cmd.tracking":
                    v.initial = False
                    v.set(False)

    def _capture_baseline(self, blocks: dict[str, Any]) -> None:
        """What an operator does before a run: magnet away, average, save, subtract."""
        adc = next((b for b in blocks.values() if type(b).__name__ == "AdcToField"), None)
        if adc is None:
            return
        samples = [self.twin.baseline_counts().astype(float) for _ in range(100)]
        counts = np.mean(samples, axis=0)
        # Through the calibration the block applies (none when it is disabled).
        gain, offset = adc.effective_calibration()
        field_mT = gain * (counts * adc.full_scale_mT / adc.full_scale_counts - offset)
        adc.set_param("baseline_mT", field_mT.tolist())

    @staticmethod
    def _task_of_device(plc: Plc, device: str) -> Task:
        for task in plc.tasks:
            if any(d.name == device for d in task.drivers):
                return task
        return plc.tasks[0]

    # -- each cycle -------------------------------------------------------------

    def _positions(self) -> np.ndarray:
        if not self.drive_sims:
            return np.zeros(4)
        parts = [np.asarray(s.positions_counts(), dtype=float) for s in self.drive_sims]
        return np.concatenate(parts)[:4]

    def _step(self, now_s: float) -> None:
        if self._stepped:
            dt = 0.0 if self._last_step_s is None else now_s - self._last_step_s
            if dt > 0.0:
                for sim in self._stepped:
                    sim.step(dt)
            self._last_step_s = now_s
        truth = self.twin.step(now_s, self._positions())
        self.adc_sim.set_counts(self.twin.adc_counts())
        self._truth = truth
        v = self._vars
        if v:
            g = truth.magnet_global_mm
            for name, value in (("sim.true_x_mm", g[0]), ("sim.true_y_mm", g[1]),
                                ("sim.true_z_mm", g[2]), ("sim.true_ee_x_mm", truth.ee_xy_mm[0]),
                                ("sim.true_ee_y_mm", truth.ee_xy_mm[1])):
                var = v.get(name)
                if var is not None:
                    var.value = float(value)
                    var.timestamp_s = now_s

    def _observe(self, task: Task, now_s: float) -> None:
        truth = self._truth
        r = self.record
        r.t.append(now_s)
        r.scored.append(bool(self.plan.scored_at(np.array([now_s]))[0])
                        and now_s >= WARMUP_S)
        a, g = truth.magnet_array_mm, truth.magnet_global_mm
        r.true_array.append((a[0], a[1], a[2]))
        r.true_angles.append((truth.theta_deg, truth.phi_deg))
        r.true_global.append((g[0], g[1], g[2]))
        r.true_ee.append((truth.ee_xy_mm[0], truth.ee_xy_mm[1]))
        e, t = self._est, self._trk
        r.est_array.append((e.x_mm, e.y_mm, e.z_mm))
        a2 = self._angles
        if a2 is not None:
            r.est_angles.append((a2[0].value, a2[1].value))
        else:
            r.est_angles.append((e.theta_deg, e.phi_deg))
        r.est_ok.append(bool(e.ok))
        g3 = self._global
        if g3 is not None:
            r.est_global.append((g3[0].value, g3[1].value, g3[2].value))
        else:
            r.est_global.append((t.magnet_x_mm, t.magnet_y_mm, t.magnet_z_mm))
        r.ee.append((t.ee_x_mm, t.ee_y_mm))

    # -- results ----------------------------------------------------------------

    def report(self) -> dict[str, Any]:
        """Accuracy figures of the run beside the paper's values."""
        r = self.record
        out: dict[str, Any] = {"scenario": self.scenario_name,
                               "paper": PAPER.get(self.scenario_name, {})}
        if not r.t:
            return out
        mask = np.array(r.scored)
        n = int(mask.sum())
        ok = np.array(r.est_ok)
        ta, ea = np.array(r.true_array), np.array(r.est_array)
        tang, eang = np.array(r.true_angles), np.array(r.est_angles)
        tg, eg = np.array(r.true_global), np.array(r.est_global)
        ee, tee = np.array(r.ee), np.array(r.true_ee)
        loc: dict[str, Any] = {"samples": n, "lost_or_unconverged": int((~ok & mask).sum())}
        if n:
            d = ea[mask] - ta[mask]
            loc["rmse_mm"] = {k: _rms(d[:, i]) for i, k in enumerate("xyz")}
            dth = eang[mask, 0] - tang[mask, 0]
            # phi is undefined on the axis: score it only where the axis is tilted.
            tilted = tang[mask, 0] >= PHI_MIN_THETA_DEG
            dph = _wrap_deg(eang[mask, 1] - tang[mask, 1])[tilted]
            loc["rmse_deg"] = {"theta": _rms(dth), "phi": _rms(dph) if len(dph) else None}
            loc["axis_rmse_deg"] = _rms(_axis_angle_deg(tang[mask], eang[mask]))
            loc["cramer_rao_mm_deg"] = self._crb(ta[mask], tang[mask])
            crb = loc["cramer_rao_mm_deg"]
            rmse = {**loc["rmse_mm"], **loc["rmse_deg"]}
            loc["efficiency"] = {k: rmse[k] / crb[k] for k in ("x", "y", "z", "theta", "phi")
                                 if crb.get(k) and rmse.get(k) is not None}
        out["localization"] = loc
        trk: dict[str, Any] = {"samples": n}
        if n:
            dg = eg[mask] - tg[mask]
            trk["rmse_mm"] = {"x": _rms(dg[:, 0]), "y": _rms(dg[:, 1]), "z": _rms(dg[:, 2])}
            trk["max_error_mm"] = float(np.max(np.hypot(dg[:, 0], dg[:, 1])))
            trk["ee_fk_error_rmse_mm"] = {"x": _rms(ee[mask, 0] - tee[mask, 0]),
                                          "y": _rms(ee[mask, 1] - tee[mask, 1])}
        trk["ee_range_mm"] = {"x": [float(ee[:, 0].min()), float(ee[:, 0].max())],
                              "y": [float(ee[:, 1].min()), float(ee[:, 1].max())]}
        offset = np.hypot(tg[:, 0] - tee[:, 0], tg[:, 1] - tee[:, 1])
        trk["array_offset_rms_mm"] = _rms(offset)
        trk["array_offset_max_mm"] = float(offset[mask].max()) if n else None
        out["tracking"] = trk
        out["sensing_area"] = self._sensing_area()
        return out

    def _crb(self, true_array: np.ndarray,
             true_angles: np.ndarray) -> dict[str, float | None]:
        """RMS over the run of the Cramer-Rao bound at the true poses (every 10th)."""
        from function_blocks.magnetics.cramer_rao import cramer_rao_bound
        from function_blocks.magnetics.pose import Pose

        # The bound of the very model and array the PLC's estimator fits.
        estimator = self._est.estimator()
        model, array = estimator.model, estimator.array
        noise = float(self.twin.error_model.hall_noise_mT) or 1e-3
        step = max(1, len(true_array) // 200)
        bounds = [cramer_rao_bound(model, array, Pose.from_angles(list(pos), th, ph), noise)
                  for pos, (th, ph) in zip(true_array[::step], true_angles[::step], strict=True)]
        sq = np.square(bounds)
        b = np.sqrt(np.mean(sq, axis=0))
        out: dict[str, float | None] = {
            k: float(b[i]) for i, k in enumerate(("x", "y", "z", "theta", "phi"))}
        tilted = true_angles[::step, 0] >= PHI_MIN_THETA_DEG
        out["phi"] = float(np.sqrt(np.mean(sq[tilted, 4]))) if tilted.any() else None
        return out

    def _sensing_area(self) -> dict[str, Any]:
        """The area the robot can put the array under: its workspace polygon's box."""
        geom = self.geometry
        from function_blocks.cdpr.kinematics import in_workspace

        xs = np.linspace(-500, 500, 201)
        inside = [(x, y) for x in xs for y in xs if in_workspace(geom, np.array([x, y]))]
        arr = np.array(inside) if inside else np.zeros((1, 2))
        return {"x_mm": [float(arr[:, 0].min()), float(arr[:, 0].max())],
                "y_mm": [float(arr[:, 1].min()), float(arr[:, 1].max())],
                "paper_mm": [-70.0, 70.0]}

    def plot(self, path: str) -> None:
        """Draw the paper's Figure 14: true path, estimate and EE path, seen from above."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        r = self.record
        tg, eg, ee = np.array(r.true_global), np.array(r.est_global), np.array(r.ee)
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.5),
                                      gridspec_kw={"width_ratios": [1.2, 1]})
        ax.plot(tg[:, 0], tg[:, 1], "k-", lw=2.5, label="true magnet path")
        ax.plot(eg[:, 0], eg[:, 1], "r-", lw=1.0, label="estimate: FK(EE) + pose")
        ax.plot(ee[:, 0], ee[:, 1], "b--", lw=1.0, label="EE (array centre), FK of drives")
        wp = getattr(self.plan, "waypoints_mm", None)
        if wp is not None and len(wp):
            w = np.asarray(wp)
            ax.plot(w[:, 0], w[:, 1], "o", mfc="none", mec="gray", label="waypoints")
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_title(f"scenario {self.scenario_name}: paths seen from above")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        t = np.array(r.t)
        err = np.hypot(eg[:, 0] - tg[:, 0], eg[:, 1] - tg[:, 1])
        off = np.hypot(tg[:, 0] - ee[:, 0], tg[:, 1] - ee[:, 1])
        ax2.plot(t, err, "r-", lw=0.8, label="|estimate - truth| (xy)")
        ax2.plot(t, off, "b-", lw=0.8, alpha=0.6, label="|magnet - array centre| (xy)")
        ax2.axhline(3.0, color="gray", ls=":", label="3 mm deadband")
        ax2.set_xlabel("t [s]")
        ax2.set_ylabel("mm")
        ax2.set_ylim(0, max(6.0, float(np.percentile(off, 99)) * 1.2))
        ax2.grid(True, alpha=0.3)
        ax2.legend(loc="upper right", fontsize=8)
        rep = self.report()
        rm = rep.get("tracking", {}).get("rmse_mm")
        if rm:
            ax2.set_title(f"RMSE x {rm['x']:.2f} mm, y {rm['y']:.2f} mm")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def stop(self) -> None:
        """Stop the simulators (idempotent)."""
        for sim in self.drive_sims:
            sim.stop()
        self.drive_sims = []
        if self.adc_sim is not None:
            self.adc_sim.stop()
            self.adc_sim = None


@contextlib.contextmanager
def running_plc(project: Project, clock: Clock, machine: SimulatedMachine | None,
                capture_baseline: bool = True) -> Iterator[Plc]:
    """The project's PLC with its simulated machine (if any) started and attached.

    The simulators start before the PLC is built (its drivers reach them at open);
    on leaving, the PLC closes (safe state, devices released) before the simulators
    stop, also on an exception or Ctrl-C.
    """
    plc: Plc | None = None
    try:
        if machine is not None:
            machine.start()
        plc = build_plc(project, clock)
        if machine is not None:
            machine.attach(plc, capture_baseline)
        yield plc
    finally:
        if plc is not None:
            plc.close()
        if machine is not None:
            machine.stop()


_ERROR_KEYS = {
    "hall_noise_mT": "hall_noise_mT", "hall_offset_mT": "hall_offset_mT",
    "earth_bz_mT": "earth_bz_mT", "hall_gain_pct": "hall_gain_rel",
    "anchor_sigma_mm": "anchor_sigma_mm", "drum_radius_error_pct": "drum_radius_rel",
}


def _rms(x: np.ndarray) -> float:
    return float(math.sqrt(float(np.mean(np.square(x))))) if len(x) else float("nan")


def _wrap_deg(d: np.ndarray) -> np.ndarray:
    out: np.ndarray = (d + 180.0) % 360.0 - 180.0
    return out


def _axis_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    def vec(angles: np.ndarray) -> np.ndarray:
        th, ph = np.radians(angles[:, 0]), np.radians(angles[:, 1])
        return np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=1)

    dots = np.clip(np.sum(vec(a) * vec(b), axis=1), -1.0, 1.0)
    out: np.ndarray = np.degrees(np.arccos(dots))
    return out
