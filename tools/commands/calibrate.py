"""``plc calibrate``: self-calibration of the Hall array with the robot.

Offline (``--input CAL.csv``): average the recording per array position and fit.
Live (no ``--input``): add the calibration sequence to the project, run it on the
machine (the simulated one when the project has a ``simulation:`` section, on the
virtual clock), record the dwell samples and fit them the same way. Either way the
result is CAL.yaml, a ``params_file`` of the acquisition block.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from function_blocks.magnetics.array_calibration_fit import (
    ArrayCalibration,
    CalibrationFitError,
    CalibrationFitOptions,
    ScaleConstraint,
    fit_array_calibration,
)
from io_config.project import Project
from runtime.errors import PlcError
from tools.calibration.output import (
    calibration_document,
    plot_calibration,
    summary_lines,
    write_calibration,
)
from tools.calibration.recording_csv import (
    PositionAverages,
    average_positions,
    read_calibration_csv,
    write_calibration_csv,
)
from tools.run.project_loading import load

MACHINE_BUDGET_S = 60.0
"""The pattern must fit in this much machine time (the issue's target)."""


@dataclass
class CalibrateOptions:
    """What the command line asked for."""

    config: str
    output: str
    overrides: list[str]
    input: str | None = None
    plot: str | None = None
    record: str | None = None
    scale: str = ScaleConstraint.FIXED_MOMENT.value
    scenario: str | None = None
    half_width_mm: float = 20.0
    points_per_side: int = 6
    dwell_s: float = 0.8
    settle_s: float = 0.3
    quiet: bool = False


def calibrate_command(opts: CalibrateOptions) -> int:
    """Run ``plc calibrate``; returns the exit code (0 done, 1 fit refused)."""
    from tools.commands.estimate import estimator_params
    from tools.commands.estimate_offline import build_estimator

    project = load(opts.config, list(opts.overrides))
    estimator = build_estimator(estimator_params(project, None))
    model, array = estimator.model, estimator.array
    names = array.names
    truth: np.ndarray | None = None
    if opts.input is not None:
        _, ee, readings = read_calibration_csv(opts.input, names)
        source = f"plc calibrate --input {opts.input}"
    else:
        ee, readings, truth = _run_live(project, opts)
        source = "plc calibrate (live pattern" + (", simulated machine)" if truth is not None
                                                  else ")")
    averages = average_positions(ee, readings)
    try:
        scale = ScaleConstraint(opts.scale)
    except ValueError:
        raise PlcError(f"--scale: expected fixed-moment or mean-gain, found {opts.scale!r}"
                       ) from None
    cal = _fit(model, array, averages, scale, opts.input)
    noise = averages.noise_of_mean_mT()
    project_name = str(project.section("project").get("name", project.path.stem))
    doc = calibration_document(cal, names, project_name, source, noise)
    write_calibration(opts.output, doc, f"Hall array calibration of {opts.config}, "
                                        f"made by {source} on {doc.created_utc}")
    for line in summary_lines(cal, names, noise):
        print(line)
    if truth is not None:
        t = truth if scale is ScaleConstraint.FIXED_MOMENT else truth / truth.mean()
        ok = np.array([i not in cal.flagged() for i in range(len(names))])
        rms = float(np.sqrt(np.mean((cal.sensor_gain[ok] - t[ok]) ** 2)))
        print(f"twin truth: gains rms error {100 * rms:.4f} % (spread of the true gains "
              f"{100 * float(np.std(t)):.3f} %)")
    if opts.plot:
        plot_calibration(opts.plot, cal, names, None if truth is None else (
            truth if scale is ScaleConstraint.FIXED_MOMENT else truth / truth.mean()))
        print(f"wrote {opts.plot}")
    print(f"{opts.output}: calibration of {len(names)} channels; use it with "
          f"'params_file: {opts.output}' on the acquisition block (a list of files "
          "takes a baseline too), or 'plc estimate --calibration'")
    return 0


def _fit(model: Any, array: Any, averages: PositionAverages, scale: ScaleConstraint,
         src: str | None) -> ArrayCalibration:
    where = f"{src}: " if src else ""
    try:
        return fit_array_calibration(model, array, averages.ee_xy_mm, averages.readings_mT,
                                     CalibrationFitOptions(scale=scale))
    except CalibrationFitError as err:
        raise PlcError(f"{where}{err} ({averages.ee_xy_mm.shape[0]} positions of at least "
                       f"5 samples, {averages.dropped_samples} samples dropped)") from err


def _run_live(project: Project, opts: CalibrateOptions) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray | None]:
    """Run the pattern; (ee (S, 2), field (S, n), true sensor gains or None)."""
    from function_blocks.acquisition.calibration_sequence import CalibrationSequence
    from io_config.builder import make_clock
    from runtime.plc import PlcState
    from tools.calibration.procedure import add_calibration_sequence
    from tools.commands.console import progress_line
    from tools.simulation.machine import SimulatedMachine
    from tools.simulation.project_simulation import running_plc

    params: dict[str, object] = {
        "half_width_mm": opts.half_width_mm, "points_per_side": opts.points_per_side,
        "dwell_s": opts.dwell_s, "settle_s": opts.settle_s}
    calibrated, wiring = add_calibration_sequence(project, params)
    simulated = bool(calibrated.section("simulation")) and bool(
        calibrated.section("simulation").get("enabled", True))
    clock = make_clock(calibrated, virtual=simulated)
    machine = SimulatedMachine.from_project(calibrated, opts.scenario or "resting", clock)
    if machine is None:
        print("plc calibrate: the magnet must rest under the array; the robot moves the "
              f"array through {opts.points_per_side ** 2} positions (+-{opts.half_width_mm:g}"
              " mm) in 3 s (Ctrl-C aborts)", file=sys.stderr)
        time.sleep(3.0)
    with running_plc(calibrated, clock, machine) as plc:
        block = next(b for b in plc.blocks() if b.name == wiring.sequence_block)
        assert isinstance(block, CalibrationSequence)
        if "cmd.tracking" in plc.image:
            plc.image["cmd.tracking"].set(False)
        dt = plc.tasks[0].config.interval_s
        axis = next(b for b in plc.blocks() if b.name == wiring.axis_block)
        # The drives enable through their state machines first.
        for _ in range(int(10.0 / dt)):
            plc.run(dt)
            if bool(getattr(axis, "in_position", False)):
                break
            _check(plc, PlcState)
        else:
            raise PlcError("the axis did not come ready (in_position) within 10 s")
        block.start = True
        t0 = plc.time_s
        budget = 3.0 * MACHINE_BUDGET_S
        last = -1.0
        while not (block.done or block.error):
            plc.run(0.1)
            _check(plc, PlcState)
            if not opts.quiet and plc.time_s - last >= 2.0:
                last = plc.time_s
                progress_line(f"calibrate: position {block.position}/{block.positions}, "
                              f"{block.progress_pct:5.1f}%, machine time "
                              f"{plc.time_s - t0:5.1f} s")
            if plc.time_s - t0 > budget:
                raise PlcError(f"the pattern did not finish within {budget:g} s of machine "
                               "time")
        elapsed = plc.time_s - t0
        if not opts.quiet:
            progress_line(f"calibrate: {block.positions} positions in {elapsed:.1f} s of "
                          "machine time", final=True)
        if block.error:
            faults = [f.message for f in plc.faults if f.source == wiring.sequence_block]
            raise PlcError("the calibration pattern stopped: " + (faults[-1] if faults
                                                                  else "axis timeout"))
        t, ee, field = block.recording()
        if opts.record:
            try:
                write_calibration_csv(opts.record, t, ee, field, tuple(
                    f"hes{i:02d}" for i in range(field.shape[1])))
            except OSError as err:
                raise PlcError(f"{opts.record}: cannot write the recording: {err}") from err
            print(f"wrote {opts.record} ({t.shape[0]} samples)")
        print(f"pattern: {block.positions} positions, {elapsed:.1f} s of machine time "
              f"({'virtual' if clock.is_virtual else 'real'} clock)")
        truth = None if machine is None else machine.twin.errors.hall_gain.copy()
        return ee, field, truth


def _check(plc: Any, state_enum: Any) -> None:
    if plc.state is state_enum.ERROR:
        raise PlcError("the PLC went to ERROR during the calibration: "
                       + "; ".join(f"{f.source}: {f.message}" for f in plc.faults[-3:]))
