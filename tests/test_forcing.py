"""The force table: checks, the points of the cycle, release, audit (virtual clock)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from io_config.builder import build_plc
from io_config.project import load_project
from runtime.address import Area
from runtime.binding import BlockCall, PortBinding
from runtime.clock import VirtualClock
from runtime.drivers.base import Driver
from runtime.errors import BindingError, ConfigError, OutOfRangeError
from runtime.fault_sink import FaultSink
from runtime.faults import Fault, Severity
from runtime.forcing import ForceAction, ForcePoint, ForceRefused, ForceTable
from runtime.function_block import CycleContext, FunctionBlock, Input, Output
from runtime.iec_types import IecType
from runtime.plc import Plc, PlcState
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.task import Task, TaskConfig
from tools.run.report import base_report, summary_lines

ROOT = Path(__file__).resolve().parents[1]
CYCLE_S = 0.010


class Doubler(FunctionBlock):
    """y = 2 * x; remembers what it read each cycle."""

    x = Input[float](IecType.LREAL)
    y = Output[float](IecType.LREAL)

    def __init__(self, name: str, params: dict[str, object] | None = None) -> None:
        super().__init__(name, params)
        self.seen: list[float] = []

    def call(self, ctx: CycleContext) -> None:
        self.seen.append(float(self.x))
        self.y = 2.0 * self.x


class Device(Driver):
    """Latches ``sensor`` from ``reading`` (every cycle, or only when it changes) and
    records the ``actuator`` value each publish."""

    kind = "fake"

    def __init__(self, image: ProcessImage, sink: FaultSink, every_cycle: bool = True
                 ) -> None:
        super().__init__("dev", {}, image, sink.report)
        self.sensor = image["sensor"]
        self.actuator = image["actuator"]
        self.reading = 1.0
        self.every_cycle = every_cycle
        self._last: float | None = None
        self.latched: list[float] = []
        self.published: list[float] = []

    def open(self) -> None:
        pass

    def read_inputs(self, now_s: float) -> None:
        if self.every_cycle or self.reading != self._last:
            self.sensor.set(self.reading, Quality.GOOD, now_s)
            self._last = self.reading
        self.latched.append(self.reading)

    def write_outputs(self, now_s: float) -> None:
        self.published.append(float(self.actuator.value))

    def await_inputs(self, timeout_s: float) -> bool:
        return True

    def close(self) -> None:
        pass


def make_plc(every_cycle: bool = True) -> tuple[Plc, Device, Doubler]:
    image = ProcessImage()
    sensor = image.add(Variable("sensor", Area.INPUT, IecType.LREAL, minimum=-10.0,
                                maximum=10.0))
    actuator = image.add(Variable("actuator", Area.OUTPUT, IecType.LREAL, safe_value=-1.0))
    image.add(Variable("setpoint", Area.MEMORY, IecType.LREAL, writable=True))
    image.add(Variable("flags", Area.MEMORY, IecType.BOOL, (3,)))
    image.add(Variable("drv.w1.target_position", Area.OUTPUT, IecType.DINT,
                       drive_command=True))
    block = Doubler("double")
    call = BlockCall(block, [PortBinding("x", (sensor,))], [PortBinding("y", (actuator,))])
    sink = FaultSink()
    device = Device(image, sink, every_cycle)
    task = Task(TaskConfig("main", CYCLE_S), [device], [call], sink.report)
    return Plc(image, [task], [device], clock=VirtualClock(), faults=sink), device, block


def cycles(plc: Plc, n: int = 1) -> None:
    plc.run(n * CYCLE_S)


# -- checks ---------------------------------------------------------------------------


def test_force_is_checked_like_a_write_and_names_the_variable() -> None:
    plc, _, _ = make_plc()
    with pytest.raises(BindingError, match="nope"):
        plc.force("nope", 1.0, "test")
    with pytest.raises(OutOfRangeError,
                       match=r"cannot force sensor: expected a value <= 10, found 11"):
        plc.force("sensor", 11.0, "test")
    with pytest.raises(ValueError, match=r"cannot force sensor: expected a number"):
        plc.force("sensor", "high", "test")
    with pytest.raises(ValueError, match=r"cannot force flags: expected an array of shape"):
        plc.force("flags", [True], "test")
    with pytest.raises(ValueError, match="cannot force sensor: expected a finite number"):
        plc.force("sensor", float("nan"), "test")
    assert plc.force_list() == []
    assert plc.forces.events() == []


def test_a_drive_command_needs_force_allowed() -> None:
    plc, _, _ = make_plc()
    with pytest.raises(ForceRefused, match=r"drv.w1.target_position commands a drive.*"
                                           r"force: allowed"):
        plc.force("drv.w1.target_position", 100, "test")
    assert isinstance(ForceRefused("x"), PermissionError)
    plc.image["drv.w1.target_position"].force_allowed = True
    assert plc.force("drv.w1.target_position", 100, "test")["value"] == 100


def test_a_block_parameter_is_written_not_forced(tmp_path: Path) -> None:
    project = load_project(_project(tmp_path, "  extra: {type: BOOL}\n"))
    plc = build_plc(project, VirtualClock())
    with pytest.raises(BindingError, match=r"lowpass\.cutoff_hz is a block parameter"):
        plc.force("lowpass.cutoff_hz", 10.0, "t")


def test_release_of_a_variable_not_forced_is_refused() -> None:
    plc, _, _ = make_plc()
    with pytest.raises(KeyError, match="sensor is not forced"):
        plc.release_force("sensor", "test")
    with pytest.raises(BindingError):
        plc.release_force("nope", "test")


# -- the points of the cycle ------------------------------------------------------------


def test_forced_input_reaches_the_blocks_the_same_cycle_and_release_the_next() -> None:
    plc, device, block = make_plc()
    device.reading = 3.0
    cycles(plc, 2)
    assert block.seen == [3.0, 3.0]
    plc.force("sensor", 7.5, "test")
    cycles(plc)
    # This cycle's latch read the device's 3.0; the blocks of the same cycle saw 7.5.
    assert device.latched[-1] == 3.0
    assert block.seen[-1] == 7.5
    assert device.published[-1] == 15.0
    assert plc.snapshot()[2]["sensor"][0] == 7.5
    device.reading = 4.0
    cycles(plc)
    assert block.seen[-1] == 7.5
    plc.release_force("sensor", "test")
    cycles(plc)
    assert block.seen[-1] == 4.0  # the device's value, the first cycle after the release
    assert plc.image["sensor"].value == 4.0
    plc.close()


def test_release_gives_the_device_value_when_the_device_writes_only_on_change() -> None:
    plc, device, block = make_plc(every_cycle=False)
    device.reading = 2.0
    cycles(plc)
    plc.force("sensor", 9.0, "test")
    cycles(plc, 3)
    assert block.seen[-3:] == [9.0, 9.0, 9.0]
    plc.release_force("sensor", "test")
    cycles(plc)
    assert block.seen[-1] == 2.0  # its last latched value, not the forced one
    device.reading = 5.0
    plc.force("sensor", 9.0, "test")
    cycles(plc)  # the device's change arrives while forced
    plc.release_force("sensor", "test")
    cycles(plc)
    assert block.seen[-2:] == [9.0, 5.0]


def test_forced_output_is_what_the_device_gets_and_release_gives_the_program_value() -> None:
    plc, device, _ = make_plc()
    device.reading = 1.5
    plc.force("actuator", 42.0, "test")
    cycles(plc, 2)
    assert device.published[-2:] == [42.0, 42.0]
    assert plc.snapshot()[2]["actuator"][0] == 42.0
    plc.release_force("actuator", "test")
    cycles(plc)
    assert device.published[-1] == 3.0


def test_output_forces_wait_in_error_and_the_safe_value_wins() -> None:
    plc, device, _ = make_plc()
    plc.force("actuator", 42.0, "test")
    cycles(plc)
    assert device.published[-1] == 42.0
    plc.report(Fault("test", "boom", "a fault", Severity.ERROR))
    cycles(plc, 2)
    assert plc.state is PlcState.ERROR
    assert device.published[-1] == -1.0
    assert plc.status()["forces"] == {"count": 1, "names": ["actuator"],
                                      "suspended": ["actuator"]}
    plc.command("ack")
    cycles(plc)
    assert plc.state is PlcState.STOP
    assert device.published[-1] == 42.0  # STOP: forced outputs apply again


def test_the_stop_sequence_publishes_safe_outputs_not_forced_ones() -> None:
    plc, device, _ = make_plc()
    plc.force("actuator", 42.0, "test")
    cycles(plc)
    assert device.published[-1] == 42.0
    report = plc.shut_down()
    assert report.cycles >= 1 and device.published[-1] == -1.0
    assert plc.force_list()[0]["name"] == "actuator"  # still listed: the run just ends
    plc.close()


def test_forced_memory_and_array_and_writes_under_a_force() -> None:
    plc, _, _ = make_plc()
    plc.force("flags", [True, False, True], "test")
    plc.force("setpoint", 5.0, "test")
    cycles(plc)
    np.testing.assert_array_equal(plc.image["flags"].value, [True, False, True])
    assert plc.image["setpoint"].value == 5.0
    plc.write_variable("setpoint", 2.0)  # the operator's write lands under the force
    cycles(plc)
    assert plc.image["setpoint"].value == 5.0
    plc.release_all_forces("test")
    cycles(plc)
    assert plc.image["setpoint"].value == 2.0
    np.testing.assert_array_equal(plc.image["flags"].value, [False, False, False])


def test_forcing_again_changes_the_value() -> None:
    plc, _, block = make_plc()
    plc.force("sensor", 1.0, "a")
    cycles(plc)
    plc.force("sensor", 2.0, "b")
    cycles(plc)
    assert block.seen[-2:] == [1.0, 2.0]
    assert [f["by"] for f in plc.force_list()] == ["b"]


# -- audit ------------------------------------------------------------------------------


def test_every_force_and_release_is_audited_in_log_status_and_report(
        caplog: pytest.LogCaptureFixture) -> None:
    plc, _, _ = make_plc()
    cycles(plc, 3)
    with caplog.at_level(logging.INFO, logger="runtime.forcing"):
        entry = plc.force("sensor", 2.5, "hmi 127.0.0.1 (alice@bench)")
        plc.force("actuator", 1.0, "cli")
        plc.release_force("sensor", "bob")
        assert plc.release_all_forces("carol") == ["actuator"]
    assert entry["point"] == ForcePoint.AFTER_LATCH.value and entry["area"] == "I"
    events = plc.forces.events()
    assert [e.action for e in events] == [ForceAction.FORCE, ForceAction.FORCE,
                                          ForceAction.RELEASE, ForceAction.RELEASE_ALL]
    assert events[0].by == "hmi 127.0.0.1 (alice@bench)"
    assert events[0].plc_time_s == pytest.approx(0.02)
    assert events[0].wall_time.endswith("+00:00")
    lines = [r.getMessage() for r in caplog.records]
    assert "sensor forced to 2.5 by hmi 127.0.0.1 (alice@bench)" in lines[0]
    assert "sensor released by bob" in lines[2]
    assert "all forces released (actuator) by carol" in lines[3]
    report = base_report(plc, 0.03, 1.0)
    assert report["forces"]["active"] == []
    assert [e["action"] for e in report["forces"]["events"]] == [
        "force", "force", "release", "release_all"]
    assert any("4 force/release event(s)" in line for line in summary_lines(report))


def test_status_counts_and_names_the_forces() -> None:
    plc, _, _ = make_plc()
    assert plc.status()["forces"] == {"count": 0, "names": [], "suspended": []}
    plc.force("sensor", 1.0, "t")
    plc.force("setpoint", 1.0, "t")
    # In effect from the next cycle boundary on (the value and the mark together).
    assert plc.status()["forces"]["count"] == 0
    cycles(plc)
    assert plc.status()["forces"]["count"] == 2
    assert plc.status()["forces"]["names"] == ["sensor", "setpoint"]


def test_a_table_unused_costs_nothing_on_the_cycle() -> None:
    table = ForceTable(ProcessImage())
    table.sync()
    assert not table.active


def test_a_fresh_plc_has_no_forces() -> None:
    """Forces live in memory only: a restart (a new PLC) begins without."""
    plc, _, _ = make_plc()
    plc.force("sensor", 1.0, "t")
    again, _, _ = make_plc()
    assert again.force_list() == [] and again.forces.events() == []


# -- the project file -------------------------------------------------------------------


def _project(tmp_path: Path, variables: str) -> Path:
    base = (ROOT / "io_config" / "capsule_tracking.yaml").resolve()
    path = tmp_path / "forcing.yaml"
    path.write_text(f"extends: {base}\nvariables:\n{variables}")
    return path


def test_force_allowed_on_a_drive_variable_from_the_project(tmp_path: Path) -> None:
    project = load_project(_project(tmp_path, "  drives.winch1.target_position: "
                                              "{force: allowed}\n"))
    plc = build_plc(project, VirtualClock())
    assert plc.image["drives.winch1.target_position"].force_allowed
    assert plc.force("drives.winch1.target_position", 10, "t")["value"] == 10
    with pytest.raises(ForceRefused, match=r"drives\.winch2\.target_position"):
        plc.force("drives.winch2.target_position", 10, "t")
    with pytest.raises(ForceRefused, match=r"drives\.winch1\.enable"):
        plc.force("drives.winch1.enable", True, "t")
    plc.force("drives.winch1.position_actual", 5, "t")  # an input: no permission needed


def test_force_annotation_of_an_unknown_name_is_reported(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_project(_project(tmp_path, "  drives.winch9.enable: {force: allowed}\n"))
    assert any("variables.drives.winch9.enable" in i and "no device declares" in i
               for i in info.value.issues)


def test_force_value_and_missing_type_are_reported(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_project(_project(tmp_path, "  extra: {unit: mm}\n"
                                        "  other: {type: BOOL, force: always}\n"))
    issues = "\n".join(info.value.issues)
    assert "variables.extra: missing required key 'type'" in issues
    assert "variables.other.force" in issues


def test_force_allowed_on_a_declared_variable(tmp_path: Path) -> None:
    project = load_project(_project(tmp_path, "  extra: {type: BOOL, force: allowed}\n"))
    assert project.variables["extra"].force_allowed


def test_two_tasks_see_the_force_and_the_release_alike() -> None:
    """An input latched by one task's device and read by the other task's block."""
    image = ProcessImage()
    sensor = image.add(Variable("sensor", Area.INPUT, IecType.LREAL))
    image.add(Variable("actuator", Area.OUTPUT, IecType.LREAL))
    out2 = image.add(Variable("out2", Area.MEMORY, IecType.LREAL))
    sink = FaultSink()
    device = Device(image, sink, every_cycle=False)
    device.reading = 2.0
    fast = Task(TaskConfig("fast", CYCLE_S, priority=1), [device], [], sink.report)
    reader = Doubler("reader")
    slow = Task(TaskConfig("slow", 2 * CYCLE_S, priority=2), [],
                [BlockCall(reader, [PortBinding("x", (sensor,))],
                           [PortBinding("y", (out2,))])], sink.report)
    plc = Plc(image, [fast, slow], [device], clock=VirtualClock(), faults=sink)
    plc.run(2 * CYCLE_S)
    plc.force("sensor", 8.0, "t")
    plc.run(4 * CYCLE_S)
    assert reader.seen[-2:] == [8.0, 8.0]
    plc.release_force("sensor", "t")
    plc.run(2 * CYCLE_S)
    assert reader.seen[-1] == 2.0 and image["sensor"].value == 2.0


class RecordingRetain:
    """Stands in for the RetainStore: records the values it would save."""

    def __init__(self, image: ProcessImage, name: str) -> None:
        self.var = image[name]
        self.captured: list[float] = []
        self.closed: list[float] = []

    def restore(self, image: ProcessImage, blocks: object, report: object) -> None:
        pass

    def start(self) -> None:
        pass

    def due(self, time_s: float) -> bool:
        return True

    def capture(self, time_s: float) -> None:
        self.captured.append(float(self.var.value))

    def close(self, time_s: float) -> None:
        self.closed.append(float(self.var.value))

    def status(self) -> dict[str, object]:
        return {}


def test_retained_values_are_captured_without_the_forces() -> None:
    plc, device, block = make_plc()
    retain = RecordingRetain(plc.image, "sensor")
    plc.retain = retain  # type: ignore[assignment]
    device.reading = 3.0
    cycles(plc)
    plc.force("sensor", 9.0, "t")
    cycles(plc, 2)
    assert retain.captured[-2:] == [3.0, 3.0]
    assert block.seen[-2:] == [9.0, 9.0]
    assert plc.image["sensor"].value == 9.0  # forced again after the capture
    plc.close()
    assert retain.closed == [3.0]


def test_a_snapshot_names_the_forces_of_its_own_values_and_the_stream_shows_those() -> None:
    from hmi.web.stream import with_snapshot_forces

    plc, device, _ = make_plc()
    device.reading = 3.0
    cycles(plc)
    plc.force("sensor", 7.5, "test")
    # Asked, not yet at a boundary: the status lists it among the asked forces, the
    # published snapshot (value 3.0) does not mark it.
    _, _, values = plc.snapshot()
    assert values["sensor"][0] == 3.0 and getattr(values, "forced", None) == ()
    status = {"forces": {"count": 1, "names": ["sensor"], "suspended": []}}
    assert with_snapshot_forces(status, values)["forces"] == {
        "count": 0, "names": [], "suspended": []}
    cycles(plc)
    _, _, values = plc.snapshot()
    assert values["sensor"][0] == 7.5 and getattr(values, "forced", None) == ("sensor",)
    shown = with_snapshot_forces(plc.status(), values)["forces"]
    assert shown["names"] == ["sensor"] and shown["count"] == 1
    # The marks travel with the values through the shared-memory channel's pickle.
    import pickle

    again = pickle.loads(pickle.dumps(values, protocol=5))
    assert again == values and again.forced == ("sensor",)
    # A view whose snapshots carry no names keeps its status.
    assert with_snapshot_forces(status, dict(values)) is status
    plc.close()
