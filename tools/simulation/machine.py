"""The simulated machine: drive and ADC simulators plus the physics twin, and the run's score.

Started from a project's ``simulation:`` section by every command that simulates a
project (through :mod:`tools.simulation.project_simulation`) and by the capsule benchmarks. The
simulators are wire-level devices (:mod:`tools.sim.device_host`): the PLC reaches
them only through its drivers. They run in the PLC's process (``simulation.devices:
in_process``, the default) or in one of their own (``processes``,
:mod:`tools.sim.device_process`).

Co-simulation order in one cycle of the capsule task (reproducible on the virtual
clock, because the CANopen driver first waits for the TPDOs owed for the last SYNC):

1. input hook: read the simulated drives' true motor positions (after the last
   SYNC, i.e. at this cycle's time), step the twin to ``now`` (true EE from the true
   geometry, magnet on the scenario path, exact field, standard error model) and load
   the resulting counts into the simulated Modbus module (a device process computes
   this while the blocks run; the publish hook takes its answer before the outputs,
   and the ADC read among them, go out);
2. the drivers latch: TPDOs (positions) and the Modbus read (those counts), so the
   field sample and the drive feedback describe the same instant;
3. the blocks run; a cycle observer records truth and estimates for the report.
"""

from __future__ import annotations

import threading
from enum import Enum
from typing import Any

import numpy as np

from io_config.builder import build_plc
from io_config.project import Project
from io_config.project_schema import default_of
from io_config.section_settings import setting
from runtime.clock import Clock
from runtime.errors import ConfigError
from runtime.plc import Plc
from runtime.task import Task
from tools.sim.answer_wait import wait_for_simulated_answers
from tools.sim.device_host import DeviceHost, DeviceHostSpec, DriveSpec, ScenarioArgs
from tools.sim.device_process import DeviceProcess
from tools.simulation.schema import ERROR_MODEL, MAGNET, SIMULATION_SCHEMA
from tools.twin.plant import TruthSample
from tools.twin.run_scoring import RunRecord, plot_run, score_run

WARMUP_S = 0.5
"""Samples in the first half second (cold start, filter settling) are not scored."""


class DeviceMode(Enum):
    """Where the simulated devices run (``simulation.devices``)."""

    IN_PROCESS = "in_process"
    """Threads of the PLC's process: the lowest cycle cost on the real clock, and tests
    reach the simulators directly for fault injection (the default)."""
    PROCESSES = "processes"
    """A process of their own, reached over Modbus TCP and a CAN bridge: the
    simulators never hold the PLC's interpreter lock (isolation on the real clock)."""


class SimulatedMachine:
    """Simulators and twin wired to one project (see :meth:`from_project`).

    Parameters
    ----------
    project
        The validated project (not changed: :attr:`device_settings` points the PLC's
        drivers at the simulators).
    scenario
        Scenario name; None takes the ``simulation.scenario`` of the project.
    clock
        The PLC's clock (the twin's time is the PLC's time).
    """

    def __init__(self, project: Project, scenario: str | None, clock: Clock) -> None:
        from function_blocks.cdpr.motion_axis import CdprMotionAxis
        from function_blocks.magnetics.lm_block import LmPoseEstimator
        from function_blocks.tracking.controller import TrackingController

        self.project = project
        self.clock = clock
        self.sim = project.section("simulation")
        self.scenario_name = scenario or str(self._setting("scenario"))
        # The project's own scenario plays in a loop (the default run shows the job);
        # one named on the command line is an experiment that ends with its path.
        self.looped = scenario is None and bool(self._setting("loop"))
        self.axis_block = self._block_name("axis_block", CdprMotionAxis)
        self.estimator_block = self._block_name("estimator_block", LmPoseEstimator)
        self.tracking_block = self._block_name("tracking_block", TrackingController)
        self.geometry = self._geometry()
        self.adc_name = str(self._setting("adc_device"))
        if self.adc_name not in project.devices:
            raise ConfigError([f"{project.path}:1:1: simulation.adc_device: expected one of "
                               f"the devices {sorted(project.devices)}, found {self.adc_name!r}"])
        self.drive_names = list(self.sim.get("drive_devices") or
                                [n for n, d in project.devices.items()
                                 if d.driver.kind in ("canopen", "modbus_drives")])
        self.spec = self._spec()
        # Checked by the section's schema (tools/simulation/schema.py).
        self.mode = DeviceMode(self._setting("devices"))
        try:
            self.twin = self.spec.build_twin()
        except ValueError as err:  # the scenario's name or parameters
            raise ConfigError([f"--scenario:1:1: scenario: {err}"]) from None
        self.host: DeviceHost | DeviceProcess
        if self.mode is DeviceMode.IN_PROCESS:
            self.host = DeviceHost(self.spec, self.twin)
        else:
            # The twin here is a copy for what the report reads (error model, drawn
            # errors); the one that moves lives in the device process.
            self.host = DeviceProcess(self.spec, self._child_priority())
        self.plan = self.twin.scenario
        self.device_settings: dict[str, dict[str, Any]] = {}
        """Per device, the settings that reach the simulators (their OS-assigned ports,
        the CAN bridge of the device process); the validated project is not changed."""
        self.record = RunRecord()
        self.plc: Plc | None = None
        self.threads: list[threading.Thread] = []
        """The simulators' threads in this process (known once :meth:`start` returned)."""
        self._vars: dict[str, Any] = {}
        self._step_due: float | None = None  # a device-process step sent, truth not taken
        self.lost_at_s: float | None = None
        """PLC time (s) at which the device process stopped answering (None: it did not)."""

    def _setting(self, key: str) -> Any:
        """``simulation.<key>``, or its default (written once, in the section's schema)."""
        return setting(self.sim, SIMULATION_SCHEMA, key)

    def _spec(self) -> DeviceHostSpec:
        from tools.twin.error_model import ErrorModel
        from tools.twin.magnet_field import CylinderMagnet

        sim, project = self.sim, self.project
        speed = sim.get("intestine_speed_mm_s")
        args = ScenarioArgs(self.scenario_name, tuple(self.geometry.home_xy_mm),
                            None if speed is None else float(speed), int(self._setting("seed")),
                            float(self._setting("static_height_mm")), self.looped)
        magnet = sim.get("magnet", {})
        em = dict(sim.get("error_model", {}))
        name = str(em.pop("name", default_of(ERROR_MODEL, "name")))
        overrides = {_ERROR_KEYS[k]: (v / 100.0 if k.endswith("_pct") else v)
                     for k, v in em.items() if k in _ERROR_KEYS}
        from tools.sim.simulator_table import DRIVE_SIMULATORS

        drives = tuple(DriveSpec(n, project.devices[n].driver.kind,
                                 dict(project.devices[n].settings)) for n in self.drive_names)
        for drive in drives:
            if drive.kind not in DRIVE_SIMULATORS:
                raise ConfigError([f"{project.path}:1:1: simulation.drive_devices: "
                                   f"{drive.name!r} uses driver {drive.kind!r}, which has no "
                                   f"simulator (simulated: {sorted(DRIVE_SIMULATORS)})"])
        return DeviceHostSpec(
            adc_name=self.adc_name,
            adc_settings=dict(project.devices[self.adc_name].settings),
            drives=drives,
            geometry=self.geometry,
            magnet=CylinderMagnet(float(setting(magnet, MAGNET, "diameter_mm")),
                                  float(setting(magnet, MAGNET, "height_mm")),
                                  float(setting(magnet, MAGNET, "remanence_T"))),
            array=self._array(),
            error_model=ErrorModel.named(name, **overrides),
            seed=int(self._setting("seed")),
            scenario=args,
        )

    def _child_priority(self) -> int | None:
        """SCHED_FIFO priority for the device process: the cycle's, on the real clock."""
        if self.clock.is_virtual:
            return None
        from io_config.builder import plc_settings

        rt = plc_settings(self.project).realtime
        return rt.priority if rt.sched_fifo else None

    @property
    def adc_sim(self) -> Any:
        """The simulated ADC module (in-process devices only: fault injection)."""
        return self._in_process().adc_sim

    @property
    def drive_sims(self) -> list[Any]:
        """The drive simulators (in-process devices only: fault injection)."""
        return self._in_process().drive_sims

    def _in_process(self) -> DeviceHost:
        if not isinstance(self.host, DeviceHost):
            raise RuntimeError("the simulated devices run in their own process: set "
                               "simulation.devices: in_process to reach them directly")
        return self.host

    @classmethod
    def from_project(cls, project: Project, scenario: str | None, clock: Clock,
                     force: bool = False) -> SimulatedMachine | None:
        """The machine for a project with an enabled ``simulation:`` section, else None.

        ``force`` builds it from the defaults even without that section (a simulator
        serving a hardware project: ``plc sim adc`` on ``capsule_tracking_hw.yaml``).
        """
        if not force and not cls.enabled_in(project):
            return None
        return cls(project, scenario, clock)

    @staticmethod
    def enabled_in(project: Project) -> bool:
        """Whether the project has an enabled ``simulation:`` section."""
        sim = project.section("simulation")
        return bool(sim) and bool(setting(sim, SIMULATION_SCHEMA, "enabled"))

    # -- set-up -----------------------------------------------------------------

    def _block_name(self, key: str, cls: type) -> str:
        name = self.sim.get(key)
        if name is None:
            found = [b for b, spec in self.project.blocks.items() if issubclass(spec.cls, cls)]
            if not found:
                raise ConfigError([f"{self.project.path}:1:1: simulation.{key}: the project "
                                   f"has no {cls.__name__} block (name one with "
                                   f"simulation.{key})"])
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

        spec = self.project.blocks[self.estimator_block]
        # The block's own defaults for what the project does not set.
        p = {k: port.default for k, port in spec.cls.ports_of("param").items()}
        p.update(spec.params)
        return HallArray(int(p["cols"]), int(p["rows"]), float(p["pitch_mm"]))

    def scenario_duration_s(self) -> float:
        """Duration of the selected scenario (s)."""
        return float(self.plan.duration_s)

    def start(self) -> None:
        """Start the simulators before the PLC opens its devices."""
        self.device_settings = self.host.start()
        self.threads = list(self.host.threads)

    def set_magnet_present(self, present: bool) -> None:
        """Put the magnet on the bed or take it away (``plc baseline``)."""
        self.host.set_magnet_present(present)

    def build_plc(self) -> Plc:
        """The project's PLC, its devices pointed at the simulators (after :meth:`start`)."""
        return build_plc(self.project, self.clock, self.device_settings)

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
        wait_for_simulated_answers(plc)
        adc_task = self._task_of_device(plc, self.adc_name)
        adc_task.input_hooks.append(self._step)
        adc_task.publish_hooks.append(self._finish_step)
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
        from function_blocks.acquisition.adc import AdcToField

        adc = next((b for b in blocks.values() if isinstance(b, AdcToField)), None)
        if adc is None:
            return
        # Through the block's own scale and calibration (none when it is disabled).
        field_mT = adc.calibrated_field_mT(self.host.mean_baseline_counts(100))
        adc.set_param("baseline_mT", field_mT.tolist())

    @staticmethod
    def _task_of_device(plc: Plc, device: str) -> Task:
        for task in plc.tasks:
            if any(d.name == device for d in task.drivers):
                return task
        return plc.tasks[0]

    # -- each cycle -------------------------------------------------------------

    def _step(self, now_s: float) -> None:
        """Input hook: the twin to ``now_s`` and the counts loaded (a device process
        computes it while the blocks run)."""
        self.host.begin_step(now_s)
        self._step_due = now_s

    def _finish_step(self, now_s: float) -> None:
        """Publish hook (and the observer, when a failed block skipped the publish):
        the step's truth, its counts loaded before the ADC read is sent."""
        if self._step_due is None:
            return
        due, self._step_due = self._step_due, None
        self._take_truth(self.host.end_step(), due)
        if self.host.lost is not None and self.lost_at_s is None:
            self.lost_at_s = due

    def _take_truth(self, truth: TruthSample, now_s: float) -> None:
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
        self._finish_step(now_s)
        if self.lost_at_s is not None:
            return  # no truth since the device process died: nothing to score against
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
        """Accuracy figures of the run beside the paper's values (and, if the device
        process died, when: the scores cover the run before it)."""
        report = score_run(self.record, self.scenario_name, self._est,
                           float(self.twin.error_model.hall_noise_mT), self.geometry)
        if self.lost_at_s is not None:
            report["simulation_lost"] = {"time_s": self.lost_at_s, "reason": self.host.lost}
        return report

    def plot(self, path: str) -> None:
        """Draw the paper's Figure 14 of this run (PNG at ``path``)."""
        plot_run(self.record, self.plan, self.scenario_name, self.report(), path)

    def stop(self) -> None:
        """Stop the simulators (idempotent)."""
        self.host.stop()


_ERROR_KEYS = {
    "hall_noise_mT": "hall_noise_mT", "hall_offset_mT": "hall_offset_mT",
    "earth_bz_mT": "earth_bz_mT", "hall_gain_pct": "hall_gain_rel",
    "anchor_sigma_mm": "anchor_sigma_mm", "drum_radius_error_pct": "drum_radius_rel",
}

