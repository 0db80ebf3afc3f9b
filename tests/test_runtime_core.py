"""Process image, binding, scheduler, PLC lifecycle and watchdog on the virtual clock."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from runtime.address import Area, parse_address
from runtime.binding import BlockCall, PortBinding
from runtime.clock import VirtualClock
from runtime.drivers.base import Driver
from runtime.errors import StateError
from runtime.fault_sink import FaultSink
from runtime.faults import Severity
from runtime.function_block import CycleContext, FunctionBlock, Input, Output, Param
from runtime.iec_types import IecType, parse_type
from runtime.plc import Plc, PlcSettings, PlcState
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.scheduler import Scheduler
from runtime.task import Task, TaskConfig, WatchdogReaction


class Counter(FunctionBlock):
    """Counts its calls and copies an array input to an output, scaled."""

    x = Input[np.ndarray](IecType.LREAL, shape=(3,))
    y = Output[np.ndarray](IecType.LREAL, shape=(3,))
    n = Output[int](IecType.DINT)
    k = Param[float](IecType.LREAL, default=2.0, minimum=0.0, maximum=10.0)
    busy_ms = Param[float](IecType.LREAL, default=0.0)

    def call(self, ctx: CycleContext) -> None:
        self.n += 1
        np.multiply(self.x, self.k, out=self.y)
        if self.busy_ms:
            import time

            t_end = time.perf_counter() + self.busy_ms * 1e-3
            while time.perf_counter() < t_end:
                pass


class FakeDriver(Driver):
    """Counts the calls the task makes, and can raise a fault."""

    kind = "fake"

    def __init__(self, image: ProcessImage, sink: FaultSink) -> None:
        super().__init__("fake", {}, image, sink.report)
        self.calls: list[str] = []
        self.fault_at: int | None = None
        self.safe = 0
        self.acks = 0

    def open(self) -> None:
        self.calls.append("open")

    def read_inputs(self, now_s: float) -> None:
        self.calls.append("read")
        if self.fault_at is not None and self.cycle == self.fault_at:
            self.report("lost", "device lost")

    def write_outputs(self, now_s: float) -> None:
        self.calls.append("write")

    def await_inputs(self, timeout_s: float) -> bool:
        self.calls.append("await")
        return True

    def enter_safe_state(self) -> None:
        self.safe += 1

    def acknowledge(self) -> None:
        self.acks += 1

    def close(self) -> None:
        self.calls.append("close")


class JumpingRealClock(VirtualClock):
    """Jumps to each deadline like the virtual clock but presents itself as real, so the
    watchdog's reaction (which the virtual clock only reports) can be tested without
    sleeping."""

    is_virtual = False


def make_plc(busy_ms: float = 0.0, reaction: WatchdogReaction = WatchdogReaction.WARN,
             watchdog_ms: float = 10.0,
             clock: VirtualClock | None = None) -> tuple[Plc, FakeDriver, Counter, ProcessImage]:
    image = ProcessImage()
    xin = image.add(Variable("x", Area.INPUT, IecType.LREAL, (3,), [1.0, 2.0, 3.0]))
    yout = image.add(Variable("y", Area.OUTPUT, IecType.LREAL, (3,)))
    n = image.add(Variable("n", Area.MEMORY, IecType.DINT))
    block = Counter("counter", {"busy_ms": busy_ms})
    call = BlockCall(block, [PortBinding("x", (xin,))],
                     [PortBinding("y", (yout,)), PortBinding("n", (n,))])
    sink = FaultSink()
    drv = FakeDriver(image, sink)
    task = Task(TaskConfig("main", 0.010, watchdog_s=watchdog_ms * 1e-3), [drv], [call],
                sink.report)
    plc = Plc(image, [task], [drv], PlcSettings(watchdog_reaction=reaction),
              clock or VirtualClock(), faults=sink)
    return plc, drv, block, image


def test_virtual_run_gives_exact_cycle_count_and_order() -> None:
    plc, drv, block, image = make_plc()
    plc.run(10.0)
    assert plc.tasks[0].cycles == 1000
    assert block.n == 1000 and image["n"].value == 1000
    np.testing.assert_allclose(image["y"].value, [2.0, 4.0, 6.0])
    assert drv.calls[:4] == ["open", "await", "read", "write"]
    assert plc.state is PlcState.RUN
    plc.close()
    assert drv.calls[-1] == "close"


def test_fault_puts_plc_in_safe_state_and_ack_recovers() -> None:
    plc, drv, block, image = make_plc()
    drv.fault_at = 5
    plc.run(0.1)
    assert plc.state is PlcState.ERROR
    assert drv.safe >= 1
    assert [f.code for f in plc.faults] == ["lost"]
    assert block.n == 6  # the faulted cycle still ran; later cycles run I/O only
    np.testing.assert_allclose(image["y"].value, 0.0)  # outputs at their safe values
    with pytest.raises(StateError):
        plc.command("start")
    plc.command("ack")
    plc.run(0.02)
    assert plc.state is PlcState.STOP and drv.acks == 1
    plc.command("start")
    plc.run(0.02)
    assert plc.state is PlcState.RUN
    plc.close()


def test_hooks_run_around_the_blocks_and_a_raising_hook_is_a_fault() -> None:
    plc, drv, block, _ = make_plc()
    task = plc.tasks[0]

    def before_publish(now_s: float) -> None:
        drv.calls.append(f"publish_hook n={block.n}")
        if task.cycles == 2:
            raise RuntimeError("plant model diverged")

    task.input_hooks.append(lambda now_s: drv.calls.append(f"input_hook n={block.n}"))
    task.publish_hooks.append(before_publish)
    plc.run(0.03)
    assert drv.calls[1:6] == ["await", "input_hook n=0", "read", "publish_hook n=1", "write"]
    faults = [f for f in plc.faults if f.code == "publish_hook_exception"]
    assert len(faults) == 1 and "plant model diverged" in faults[0].message
    assert faults[0].severity is Severity.ERROR


def test_unknown_command_is_refused() -> None:
    plc, *_ = make_plc()
    with pytest.raises(ValueError, match="unknown command"):
        plc.command("explode")
    plc.close()


def test_watchdog_on_the_virtual_clock_only_reports() -> None:
    plc, _, _, _ = make_plc(busy_ms=2.0, reaction=WatchdogReaction.SAFE_STATE, watchdog_ms=1.0)
    plc.run(0.05)
    assert plc.tasks[0].watchdog_trips >= 1
    assert plc.state is PlcState.RUN
    assert all(f.severity is Severity.WARNING for f in plc.faults if f.code == "watchdog")
    plc.close()


def test_watchdog_trips_after_sensitivity_overruns() -> None:
    plc, _, _, _ = make_plc(busy_ms=2.0, reaction=WatchdogReaction.SAFE_STATE, watchdog_ms=1.0,
                            clock=JumpingRealClock())
    plc.run(0.05)
    task = plc.tasks[0]
    # The first cycle is warm-up; then 2 ms cycles against a 1 ms watchdog trip it
    # after three overruns in a row, or at once when the host makes one longer than 3 ms.
    assert task.overruns >= 1
    assert task.watchdog_trips >= 1
    assert plc.state is PlcState.ERROR
    assert any(f.code == "watchdog" and f.severity is Severity.ERROR for f in plc.faults)
    plc.close()


def test_writes_are_checked_now_and_applied_at_the_boundary() -> None:
    plc, _, block, _ = make_plc()
    plc.write_variable("counter.k", 3.0)
    assert block.k == 2.0
    with pytest.raises(ValueError, match="<= 10"):
        plc.write_variable("counter.k", 11.0)
    with pytest.raises(PermissionError):
        plc.write_variable("n", 5)
    plc.run(0.01)
    assert block.k == 3.0
    plc.close()


def test_snapshot_is_a_copy() -> None:
    plc, _, _, image = make_plc()
    plc.run(0.1)
    _t, _cycle, values = plc.snapshot()
    assert values["y"][0] == [2.0, 4.0, 6.0]
    image["y"].value[0] = 99.0
    assert plc.snapshot()[2]["y"][0][0] == 2.0
    assert plc.variable_info()["counter.k"]["writable"] is True
    plc.close()


def test_two_tasks_on_one_base_tick() -> None:
    fast = Task(TaskConfig("fast", 0.002, priority=1), [], [], lambda f: None)
    slow = Task(TaskConfig("slow", 0.010, priority=5), [], [], lambda f: None)
    sched = Scheduler([slow, fast], 0.001)
    assert [t.name for t in sched.due(0)] == ["fast", "slow"]
    assert [t.name for t in sched.due(2)] == ["fast"]
    assert sched.due(1) == []
    assert sched.next_tick(0) == 2 and sched.next_tick(8) == 10
    plc = Plc(ProcessImage(), [fast, slow], [], PlcSettings(base_tick_s=0.001), VirtualClock())
    plc.run(1.0)
    assert fast.cycles == 500 and slow.cycles == 100
    plc.close()


def test_skip_counts_missed_cycles_without_burst() -> None:
    t = Task(TaskConfig("t", 0.010), [], [], lambda f: None)
    sched = Scheduler([t], 0.001)
    assert sched.skip_to(10, 9.5) == 10
    assert sched.skip_to(10, 34.2) == 40
    assert t.skipped == 3


def test_virtual_clock_has_no_drift() -> None:
    clock = VirtualClock()
    for k in range(1, 100_001):
        clock.sleep_until(k * 0.01)
    assert clock.now() == pytest.approx(1000.0, abs=1e-9)


def test_iec_types_and_addresses() -> None:
    assert parse_type("ARRAY[0..24] OF LREAL") == (IecType.LREAL, (25,))
    assert parse_type("dint[4]") == (IecType.DINT, (4,))
    with pytest.raises(ValueError, match="expected one of"):
        parse_type("FLOAT")
    with pytest.raises(ValueError, match="range"):
        IecType.INT.coerce(40000)
    # TwinCAT convention: the number is the byte offset, whatever the size.
    a = parse_address("%IW10")
    assert a.overlaps(parse_address("%IX11.3"))
    assert not a.overlaps(parse_address("%IX12.0"))
    assert not a.overlaps(parse_address("%QW10"))
    assert not parse_address("%QD4").overlaps(parse_address("%QD8"))
    assert parse_address("%MD4").overlaps(parse_address("%MW6"))
    with pytest.raises(ValueError):
        parse_address("%IX1")
    with pytest.raises(ValueError):
        parse_address("%ZW1")


def test_gathered_binding_and_worst_quality() -> None:
    image = ProcessImage()
    vs = [image.add(Variable(f"p{i}", Area.INPUT, IecType.DINT)) for i in range(3)]
    for i, v in enumerate(vs):
        v.set(10 * i, Quality.STALE if i == 1 else Quality.GOOD)

    class Sum(FunctionBlock):
        p = Input[np.ndarray](IecType.DINT, shape=(3,))
        s = Output[int](IecType.DINT)

        def call(self, ctx: CycleContext) -> None:
            self.s = int(self.p.sum())

    out = image.add(Variable("s", Area.MEMORY, IecType.DINT))
    blk = Sum("sum")
    call = BlockCall(blk, [PortBinding("p", tuple(vs), gather=True)], [PortBinding("s", (out,))])
    call.load_inputs()
    blk.call(CycleContext())
    call.store_outputs(1.0)
    assert out.value == 30
    assert blk.input_quality("p") is Quality.STALE


def test_block_parameter_checks() -> None:
    with pytest.raises(ValueError, match="unknown parameter"):
        Counter("c", {"nope": 1})
    with pytest.raises(ValueError, match=">= 0"):
        Counter("c", {"k": -1.0})


def _unused(*_: Any) -> None:
    """Keeps linters quiet about helper signatures."""


def test_watchdog_rule_counts_a_streak_or_one_long_cycle() -> None:
    task = Task(TaskConfig("t", 0.010, watchdog_s=0.001, watchdog_sensitivity=3), [], [],
                lambda f: None)
    assert [task._watchdog(ms) for ms in (2.0, 2.0, 0.5, 2.0, 2.0, 2.0)] == [
        False, False, False, False, False, True]
    assert task._watchdog(3.5) is True  # one cycle over 3 x the watchdog
    assert task.overruns == 6


class SlowFirstCall(FunctionBlock):
    """Burns 30 ms of host time on its first call only (a lazy allocation, a cold start)."""

    n = Output[int](IecType.DINT)

    def call(self, ctx: CycleContext) -> None:
        import time

        if self.n == 0:
            t_end = time.perf_counter() + 0.030
            while time.perf_counter() < t_end:
                pass
        self.n += 1


def test_first_cycle_is_warm_up_not_a_watchdog_trip() -> None:
    image = ProcessImage()
    n = image.add(Variable("n", Area.MEMORY, IecType.DINT))
    sink = FaultSink()
    call = BlockCall(SlowFirstCall("slow"), [], [PortBinding("n", (n,))])
    task = Task(TaskConfig("main", 0.010, watchdog_s=0.010), [], [call], sink.report)
    plc = Plc(image, [task], [], PlcSettings(watchdog_reaction=WatchdogReaction.SAFE_STATE),
              JumpingRealClock(), faults=sink)
    plc.run(0.05)
    assert task.cycles == 5
    assert task.exec_stats.count == 4  # statistics start after the first complete cycle
    assert task.overruns == 0 and task.watchdog_trips == 0
    assert plc.state is PlcState.RUN and plc.faults == []
    plc.close()
