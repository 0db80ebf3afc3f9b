"""``io_config/winch_demo.yaml`` on the virtual clock: two CANopen winches and one Modbus
winch, homed and moved by the ST sequence through MC_MoveAbsolute, MC_MoveRelative,
MC_MoveVelocity, MC_Halt, MC_MoveVelocity and MC_Stop, each on its simulated drive."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import groupby
from pathlib import Path
from typing import Any

import pytest
from canopen_rig import unique_channel

from runtime.motion.state_diagram import AxisState
from tools.plc_result import PlcResult
from tools.project_run import RunSpec, run_spec

DEMO = Path(__file__).resolve().parents[1] / "io_config" / "winch_demo.yaml"
CYCLES = 520
"""10 ms cycles: the three sequences end by 4.5 s."""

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
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_MoveAbsolute
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_MoveRelative
          S.CONTINUOUS_MOTION,                  # MC_MoveVelocity, positive
          S.DISCRETE_MOTION, S.STANDSTILL,      # MC_Halt
          S.CONTINUOUS_MOTION,                  # MC_MoveVelocity, negative
          S.STOPPING, S.STANDSTILL]             # MC_Stop, then Execute FALSE
"""The PLCopen states each axis goes through (homing by set position lasts one cycle
between two reads of MC_ReadStatus)."""

KEYS = ("step", "state", "position", "at_absolute", "at_relative", "at_halt", "at_stop")


@pytest.fixture(scope="module")
def run() -> PlcResult:
    record = ["done", "error"] + [f"{w.name}.{k}" for w in WINCHES for k in KEYS] + [
        f"{w.drive}.position_actual" for w in WINCHES]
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
    assert states == STATES


@pytest.mark.parametrize("winch", WINCHES, ids=[w.name for w in WINCHES])
def test_each_axis_reaches_the_positions_of_its_sequence(run: Any, winch: Winch) -> None:
    def at(key: str) -> float:
        return float(run.value(f"{winch.name}.{key}", cycle=-1))

    # The discrete moves land exactly on their target counts.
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
