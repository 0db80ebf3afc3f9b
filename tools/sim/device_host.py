"""The simulated devices of one machine and the physics twin behind them, in one process.

A :class:`DeviceHost` is what stands where the real machine stands: the ADC module
(a Modbus TCP server on 127.0.0.1), the drives (CANopen nodes on a CAN bus, or Modbus
TCP servers) and the twin that moves the magnet and turns the true robot position
into the Hall counts the module serves. The PLC reaches it only through its drivers,
plus one co-simulation call per cycle, :meth:`DeviceHost.step`, that advances the twin
to the cycle's time (see :mod:`tools.simulation.machine`).

It runs in the PLC's process (``simulation.devices: in_process``, the default) or in
a process of its own (``processes``, :mod:`tools.sim.device_process`); both build it
from the same :class:`DeviceHostSpec`, so both runs draw the same errors and noise.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from function_blocks.cdpr.geometry import CdprGeometry
from runtime.errors import ConfigError
from tools.twin.error_model import ErrorModel
from tools.twin.hall_array import HallArray
from tools.twin.magnet_field import CylinderMagnet
from tools.twin.plant import PhysicsTwin, TruthSample


@dataclass(frozen=True)
class ScenarioArgs:
    """What :func:`tools.twin.scenarios.build_scenario` is called with."""

    name: str
    centre_xy_mm: tuple[float, float]
    speed_mm_s: float | None
    seed: int
    static_height_mm: float
    looped: bool = False


@dataclass(frozen=True)
class DriveSpec:
    """One drive device of the project: its name, driver kind and settings."""

    name: str
    kind: str
    settings: Mapping[str, Any]


@dataclass(frozen=True)
class DeviceHostSpec:
    """Everything a device host needs, plain data (sent to a child process as is).

    Attributes
    ----------
    adc_name, adc_settings
        The ADC module device and its settings (register map, channels).
    drives
        The drive devices, in the order whose positions make the robot's four winches.
    geometry
        NOMINAL robot geometry.
    magnet, array, error_model, seed
        The twin's magnet, Hall array, error model and random seed.
    scenario
        The magnet's path.
    """

    adc_name: str
    adc_settings: Mapping[str, Any]
    drives: tuple[DriveSpec, ...]
    geometry: CdprGeometry
    magnet: CylinderMagnet
    array: HallArray
    error_model: ErrorModel
    seed: int
    scenario: ScenarioArgs

    def build_twin(self) -> PhysicsTwin:
        """The physics twin of this spec (same errors wherever it is built)."""
        from tools.twin.scenarios import build_scenario

        s = self.scenario
        plan = build_scenario(s.name, centre_xy_mm=s.centre_xy_mm, speed_mm_s=s.speed_mm_s,
                              seed=s.seed, static_height_mm=s.static_height_mm,
                              looped=s.looped)
        return PhysicsTwin(self.geometry, self.magnet, self.array, plan, self.error_model,
                           self.seed)


class DeviceHost:
    """The simulators and the twin, started and stepped in the calling process.

    Parameters
    ----------
    spec
        The machine's devices and twin.
    twin
        The twin built from ``spec`` (:meth:`DeviceHostSpec.build_twin`), if the caller
        has it already.
    """

    def __init__(self, spec: DeviceHostSpec, twin: PhysicsTwin | None = None) -> None:
        self.spec = spec
        self.twin = twin if twin is not None else spec.build_twin()
        self.adc_sim: Any = None
        """The simulated ADC module (:class:`tools.sim.modbus_adc.SimulatedAdcModule`)."""
        self.drive_sims: list[Any] = []
        """The drive simulators, in ``spec.drives`` order."""
        self.threads: list[threading.Thread] = []
        """The simulators' threads (known once :meth:`start` returned)."""
        self._stepped: list[Any] = []  # advanced here each cycle, not by a SYNC
        self._last_step_s: float | None = None
        self._stepped_truth: TruthSample | None = None
        self.lost: str | None = None
        """Why the devices stopped answering: never, in this process (as
        :attr:`tools.sim.device_process.DeviceProcess.lost`)."""

    def start(self) -> dict[str, dict[str, Any]]:
        """Start every simulator; the settings the PLC's drivers need to reach them.

        Returns
        -------
        dict
            Device name -> settings replacing the project's (host, port, channel...).

        Raises
        ------
        ConfigError
            When a drive's driver has no simulator (the machine checks it first).
        """
        before = set(threading.enumerate())
        try:
            return self._start()
        finally:
            self.threads = [t for t in threading.enumerate() if t not in before]

    def _start(self) -> dict[str, dict[str, Any]]:
        from tools.sim.modbus_adc import SimulatedAdcModule
        from tools.sim.simulator_table import DRIVE_SIMULATORS

        settings: dict[str, dict[str, Any]] = {}
        spec = self.spec
        self.adc_sim = SimulatedAdcModule(spec.adc_settings, "127.0.0.1", 0, spec.adc_name)
        port = self.adc_sim.start()
        settings[spec.adc_name] = {"host": "127.0.0.1", "port": port}
        self.adc_sim.set_counts(self.twin.adc_counts())
        for drive in spec.drives:
            start = DRIVE_SIMULATORS.get(drive.kind)
            if start is None:
                raise ConfigError([f"simulation.drive_devices: {drive.name!r} uses driver "
                                   f"{drive.kind!r}, which has no simulator (simulated: "
                                   f"{sorted(DRIVE_SIMULATORS)})"])
            started = start(drive.name, drive.settings)
            settings.setdefault(drive.name, {}).update(started.settings)
            if started.stepped:
                self._stepped.append(started.simulator)
            self.drive_sims.append(started.simulator)
        return settings

    def positions_counts(self) -> np.ndarray:
        """True winch positions (counts), the first four of the drives', (4,)."""
        if not self.drive_sims:
            return np.zeros(4)
        parts = [np.asarray(s.positions_counts(), dtype=float) for s in self.drive_sims]
        return np.concatenate(parts)[:4]

    def step(self, now_s: float) -> TruthSample:
        """Advance the stepped drives and the twin to ``now_s`` (s); load the counts.

        Returns
        -------
        TruthSample
            The ground truth at ``now_s``.
        """
        if self._stepped:
            dt = 0.0 if self._last_step_s is None else now_s - self._last_step_s
            if dt > 0.0:
                for sim in self._stepped:
                    sim.step(dt)
            self._last_step_s = now_s
        truth = self.twin.step(now_s, self.positions_counts())
        self.adc_sim.set_counts(self.twin.adc_counts())
        return truth

    def begin_step(self, now_s: float) -> None:
        """:meth:`step` now (in this process there is nothing to overlap with)."""
        self._stepped_truth = self.step(now_s)

    def end_step(self) -> TruthSample:
        """The truth of the last :meth:`begin_step`."""
        assert self._stepped_truth is not None, "end_step before begin_step"
        return self._stepped_truth

    def mean_baseline_counts(self, samples: int) -> np.ndarray:
        """Mean of ``samples`` ADC readings without the magnet, (n,) counts (float)."""
        draws = [self.twin.baseline_counts().astype(float) for _ in range(samples)]
        return np.asarray(np.mean(draws, axis=0), dtype=float)

    def set_magnet_present(self, present: bool) -> None:
        """Put the magnet on the bed or take it away (baseline capture)."""
        self.twin.set_magnet_present(present)

    def stop(self) -> None:
        """Stop the simulators (idempotent)."""
        for sim in self.drive_sims:
            sim.stop()
        self.drive_sims = []
        self._stepped = []
        if self.adc_sim is not None:
            self.adc_sim.stop()
            self.adc_sim = None
