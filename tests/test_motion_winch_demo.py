"""``io_config/winch_demo.yaml`` on the virtual clock: two CANopen winches and one Modbus
winch, homed and moved by the ST sequence through MC_MoveAbsolute, MC_MoveRelative,
MC_MoveVelocity, MC_Halt, MC_MoveVelocity and MC_Stop, each on its simulated drive;
and a scripted drive fault of one winch during its move: that axis alone in ErrorStop,
the PLC in RUN, the other two stopped by the program at their own deceleration."""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import groupby, pairwise
from pathlib import Path
from typing import Any

import pytest
from canopen_rig import unique_channel

from runtime.drivers.cia402.state import Cia402State
from runtime.motion.state_diagram import AxisState
from tools.cli import main
from tools.compliance.plc_result import PlcResult
from tools.compliance.project_run import RunSpec, run_spec

DEMO = Path(__file__).resolve().parents[1] / "io_config" / "winch_demo.yaml"
CYCLES = 560
"""10 ms cycles: the three sequences end by 5.1 s."""

S = AxisState


@dataclass(frozen=True)
class Winch:
    """One winch's sequence, as ``WINCH_DEMO`` gives it (mm, counts per mm)."""

    name: str
    drive: str
    counts_per_mm: float
    home: float
    absolute: float
    relative: float


WINCHES = (
    Winch("winch1", "drives.winch1", 1000.0, 100.0, 400.0, -150.0),
    Winch("winch2", "drives.winch2", 1000.0, 50.0, 250.0, 80.0),
    Winch("winch3", "mb_drives.winch3", 512.0, 0.0, 120.0, 30.0),
)

STATES = [S.DISABLED, S.STANDSTILL,             # power on
          S.HOMING, S.STANDSTILL,               # MC_Home by the drive (CANopen)
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_MoveAbsolute
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_MoveRelative
          S.CONTINUOUS_MOTION,                  # MC_MoveVelocity, positive
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_Halt
          S.CONTINUOUS_MOTION,                  # MC_MoveVelocity, negative
          S.STOPPING, S.STANDSTILL]             # MC_Stop, then Execute FALSE
"""The PLCopen states each axis goes through. Homing by set position (winch3) lasts one
cycle between two reads of MC_ReadStatus: no Homing seen there."""

KEYS = ("step", "state", "position", "at_absolute", "at_relative", "at_halt", "at_stop")


@pytest.fixture(scope="module")
def run() -> PlcResult:
    record = ["done", "error"] + [f"{w.name}.{k}" for w in WINCHES for k in KEYS] + [
        f"{w.drive}.position_actual" for w in WINCHES] + [
        f"axes.{w.name}.{k}" for w in WINCHES for k in ("state", "position", "velocity",
                                                        "error_id")]
    spec = RunSpec(config=str(DEMO), cycles=CYCLES, virtual=True, simulate=True,
                   overrides=(f"devices.drives.channel={unique_channel('winch')}",),
                   scenario=None, record=tuple(record))
    return PlcResult(spec, run_spec(spec))


def test_the_demo_runs_its_sequence_to_the_end_in_run(run: Any) -> None:
    run.assert_state("run")
    run.assert_no_faults("warning")
    run.assert_value("done", cycle=-1, expected=True)
    run.assert_value("error", cycle=-1, expected=False)
    for w in WINCHES:
        run.assert_value(f"{w.name}.step", cycle=-1, expected=100)


@pytest.mark.parametrize("winch", WINCHES, ids=[w.name for w in WINCHES])
def test_each_axis_goes_through_the_states_of_its_sequence(run: Any, winch: Winch) -> None:
    states = [AxisState(k) for k, _ in groupby(run.values(f"{winch.name}.state"))]
    drive_homed = winch.drive.startswith("drives.")
    assert states == (STATES if drive_homed else STATES[:2] + STATES[4:])


@pytest.mark.parametrize("winch", WINCHES, ids=[w.name for w in WINCHES])
def test_each_axis_reaches_the_positions_of_its_sequence(run: Any, winch: Winch) -> None:
    def at(key: str) -> float:
        return float(run.value(f"{winch.name}.{key}", cycle=-1))

    # The discrete moves land exactly on their target counts (from the home, which
    # reads MC_Home.Position: the edge of the home switch for winch1 and winch2).
    assert at("at_absolute") == winch.absolute
    assert at("at_relative") == winch.absolute + winch.relative
    # The halt stops the positive velocity move beyond where it was given, the stop the
    # negative one below where it was given.
    steps = run.values(f"{winch.name}.step")
    positions = run.values(f"{winch.name}.position")
    halted_from = positions[steps.index(50)]
    stopped_from = positions[steps.index(70)]
    assert winch.absolute + winch.relative < halted_from < at("at_halt")
    assert at("at_stop") < stopped_from < at("at_halt")
    # The axis's position is the drive's counts, scaled, from the home position.
    counts = run.value(f"{winch.drive}.position_actual", cycle=-1)
    assert counts == round((at("at_stop") - winch.home) * winch.counts_per_mm)
    assert at("position") == at("at_stop")


@pytest.mark.parametrize("winch", WINCHES, ids=[w.name for w in WINCHES])
def test_the_axis_status_variables_show_what_the_program_reads(run: Any, winch: Winch) -> None:
    # axes.<name>.state/.position are written by the axis's cycle, before the program's
    # MC_ReadStatus and MC_ReadActualPosition read the same axis in the same cycle.
    names = {S.DISABLED: "Disabled", S.STANDSTILL: "Standstill", S.HOMING: "Homing",
             S.DISCRETE_MOTION: "DiscreteMotion", S.CONTINUOUS_MOTION: "ContinuousMotion",
             S.STOPPING: "Stopping", S.ERROR_STOP: "ErrorStop"}
    read = [names[AxisState(k)] for k in run.values(f"{winch.name}.state")]
    assert run.values(f"axes.{winch.name}.state") == read
    assert run.values(f"axes.{winch.name}.position") == run.values(f"{winch.name}.position")
    assert set(run.values(f"axes.{winch.name}.error_id")) == {0}
    # Within the axis's velocity limit all along, the drive's homing included (its
    # position redefined at the home is a jump of the counts, not a motion).
    limit = VELOCITY_LIMIT[winch.name]
    assert max(abs(v) for v in run.values(f"axes.{winch.name}.velocity")) <= limit * 1.01


VELOCITY_LIMIT = {"winch1": 250.0, "winch2": 250.0, "winch3": 150.0}
"""The axes' velocity limits (mm/s), as the project gives them."""


DECELERATION = {"winch1": 2000.0, "winch2": 1000.0, "winch3": 800.0}
"""The axes' deceleration limits (mm/s^2), as the project gives them."""
FAULT_AT_S = 2.5
"""While every winch moves: winch1 and winch2 in their relative move, winch3 in its
velocity move."""
DT_S = 0.01


def fault_run(faulted: Winch) -> PlcResult:
    device, drive = faulted.drive.split(".")
    record = ["done", "error", "stopped"] + [
        f"{w.name}.{k}" for w in WINCHES for k in ("step", "state")] + [
        f"{w.drive}.{role}" for w in WINCHES for role in ("state", "target_position",
                                                          "position_actual")]
    script = f"[{{at_s: {FAULT_AT_S}, device: {device}, drive: {drive}}}]"
    spec = RunSpec(config=str(DEMO), cycles=380, virtual=True, simulate=True,
                   overrides=(f"devices.drives.channel={unique_channel('winch')}",
                              f"device_simulation.drive_faults={script}"),
                   scenario=None, record=tuple(record))
    return PlcResult(spec, run_spec(spec))


FAULT_STATES = (Cia402State.FAULT.value, Cia402State.FAULT_REACTION_ACTIVE.value)


@pytest.mark.parametrize("faulted", [WINCHES[1], WINCHES[2]], ids=["canopen", "modbus"])
def test_a_drive_fault_stops_its_axis_alone_and_the_program_stops_the_others(
        faulted: Winch) -> None:
    run = fault_run(faulted)
    # No PLC fault: the drive's fault is its axis's ErrorStop, WARNINGs only.
    run.assert_state("run")
    run.assert_no_faults("error")
    run.assert_fault("axis_error_stop", source=f"axis.{faulted.name}")
    # ErrorStop in the cycle that latches the drive's Fault statusword.
    drive_states = run.values(f"{faulted.drive}.state")
    latched = next(k for k, s in enumerate(drive_states) if s in FAULT_STATES)
    states = run.values(f"{faulted.name}.state")
    assert states[latched - 1] != S.ERROR_STOP.value
    assert states[latched] == S.ERROR_STOP.value
    run.assert_value(f"{faulted.name}.step", cycle=-1, expected=999)
    run.assert_value("stopped", cycle=-1, expected=True)
    for w in WINCHES:
        if w is faulted:
            continue
        # The program gave MC_Stop in that same cycle ...
        steps = run.values(f"{w.name}.step")
        assert steps[latched - 1] in (30, 40) and steps[latched] == 90
        run.assert_value(f"{w.name}.state", cycle=-1, expected=S.STOPPING.value)
        run.assert_value(f"{w.name}.step", cycle=-1, expected=95)
        # ... and the axis stopped at its own deceleration (from the counts sent).
        counts = run.values(f"{w.drive}.target_position")[latched - 2:]
        v = [(b - a) / w.counts_per_mm / DT_S for a, b in pairwise(counts)]
        a = [(y - x) / DT_S for x, y in pairwise(v)]
        count_step = 1.0 / w.counts_per_mm / DT_S / DT_S
        assert max(abs(x) for x in a) <= DECELERATION[w.name] * 1.02 + 2.0 * count_step
        assert v[-20:] == [0.0] * 20
        # The drive stands where the last set-point is: no quick stop of the PLC.
        assert run.value(f"{w.drive}.position_actual", cycle=-1) == counts[-1]
        assert run.value(f"{w.drive}.state", cycle=-1) == \
            Cia402State.OPERATION_ENABLED.value


@pytest.mark.parametrize(("entry", "key", "needle"), [
    ("{at_s: 1.0, device: drives, drive: winch9}", "drive_faults[0].drive",
     "device 'drives' has no drive 'winch9' (its drives: winch1, winch2)"),
    ("{at_s: 1.0, device: nowhere, drive: winch1}", "drive_faults[0].device",
     "expected a canopen or modbus_drives device, found 'nowhere'"),
    ("{device: drives, drive: winch3, edge_counts: 5}", "home_switches[0].drive",
     "device 'drives' has no drive 'winch3' (its drives: winch1, winch2)"),
    ("{device: mb_drives, drive: winch3, edge_counts: 5}", "home_switches[0].device",
     "expected a canopen device, found 'mb_drives'"),
])
def test_a_simulated_fault_or_switch_that_does_not_fit_is_a_validate_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], entry: str, key: str,
        needle: str) -> None:
    from tools.cli import main

    section = key.partition("[")[0]
    overlay = tmp_path / "faulty.yaml"
    overlay.write_text(f"extends: {DEMO}\ndevice_simulation:\n  {section}:\n"
                       f"    - {entry}\n")
    assert main(["validate", str(overlay)]) == 2
    err = capsys.readouterr().err
    line = re.escape(f"device_simulation.{key}: {needle}")
    assert re.search(rf"^{re.escape(str(overlay))}:4:\d+: {line}$", err, re.M), err


def test_a_modbus_axis_in_pp_needs_its_device_in_pp(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tools.cli import main

    overlay = tmp_path / "pp.yaml"
    overlay.write_text(f"extends: {DEMO}\naxes:\n  winch3:\n    mode: pp\n")
    assert main(["validate", str(overlay)]) == 2
    err = capsys.readouterr().err
    assert re.search(rf"^{re.escape(str(overlay))}:4:\d+: axes\.winch3\.mode: mode 'pp' "
                     r"needs the device in that mode: set devices\.mb_drives\.mode: pp",
                     err, re.M), err
    overlay.write_text(f"extends: {DEMO}\naxes:\n  winch3:\n    mode: pp\n"
                       "devices:\n  mb_drives:\n    mode: pp\n")
    assert main(["validate", str(overlay)]) == 0


def test_plc_run_plot_draws_the_axes_moves(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "axes.png"
    code = main(["run", str(DEMO), "--virtual-time", "--duration", "3", "--no-hmi",
                 "--quiet", "--set", f"devices.drives.channel={unique_channel('plot')}",
                 "--plot", str(png)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert f"plc: wrote {png}" in err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 20_000  # two panels of three curves, not an empty frame


def test_plc_run_plot_without_axes_or_simulation_is_refused_before_running(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "none.png"
    code = main(["run", str(DEMO.parent / "conveyor_demo.yaml"), "--virtual-time",
                 "--duration", "1", "--no-hmi", "--quiet", "--plot", str(png)])
    err = capsys.readouterr().err
    assert code == 2
    assert "no simulation section and no axes" in err
    assert "Traceback" not in err
    assert not png.exists()
