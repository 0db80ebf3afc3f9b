"""Test rig of the motion tests: one axis on an ideal CiA 402 drive, no bus.

The drive follows the target within one cycle (its latched position answers the
set-point of the cycle before, as a CSP drive answering after the next SYNC), goes to
Operation enabled in the cycle after ``enable`` and to Fault when told to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from runtime.drivers.cia402.roles import DriveVariables, declare_drive_variables
from runtime.drivers.cia402.state import Cia402State
from runtime.function_block import CycleContext, FunctionBlock
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig
from runtime.process_image import ProcessImage, Quality

DT_S = 0.01


def config(**changes: float) -> AxisConfig:
    values: dict[str, float] = {"counts_per_unit": 1000.0, "velocity": 100.0,
                                "acceleration": 1000.0, "deceleration": 1000.0,
                                "jerk": 20000.0, "position_min": -500.0,
                                "position_max": 500.0, "following_error_window": 2.0}
    values.update(changes)
    return AxisConfig(**values)  # type: ignore[arg-type]


@dataclass
class IdealDrive:
    """A drive that does what it is told, at once."""

    roles: DriveVariables
    counts: int = 0
    enabled: bool = False
    faulted: bool = False
    lost: bool = False
    frozen: bool = False
    """Stops following the target (a following error)."""
    stuck: bool = False
    """A fault reset does not clear the fault."""

    def latch(self) -> None:
        r = self.roles
        r.position_actual.set(self.counts, Quality.BAD if self.lost else Quality.GOOD)
        r.operation_enabled.value = self.enabled and not self.lost and not self.faulted
        state = (Cia402State.FAULT if self.faulted else Cia402State.OPERATION_ENABLED
                 if self.enabled else Cia402State.SWITCH_ON_DISABLED)
        r.state.value = state.value
        r.fault.value = self.faulted or self.lost

    def respond(self) -> None:
        r = self.roles
        if r.fault_reset.value and not self.stuck:
            self.faulted = False
        self.enabled = bool(r.enable.value) and not self.faulted
        if self.enabled and not self.frozen:
            self.counts = int(r.target_position.value)


@dataclass
class AxisRig:
    axis: McAxis
    drive: IdealDrive
    blocks: list[FunctionBlock] = field(default_factory=list)
    cycles: int = 0
    setpoints: list[int] = field(default_factory=list)

    def cycle(self, n: int = 1, between: Callable[[], None] | None = None) -> None:
        """n cycles: latch, axis, blocks in order, the drive's answer."""
        for _ in range(n):
            self.drive.latch()
            self.axis.cycle(self.cycles, DT_S)
            self.setpoints.append(int(self.drive.roles.target_position.value))
            ctx = CycleContext(self.cycles * DT_S, DT_S, self.cycles,
                               axes={self.axis.name: self.axis})
            for block in self.blocks:
                block.call(ctx)
            if between is not None:
                between()
            self.drive.respond()
            self.cycles += 1

    def until(self, condition: Callable[[], bool], limit: int = 2000) -> int:
        """Cycles until ``condition`` holds (at most ``limit``)."""
        for k in range(limit):
            if condition():
                return k
            self.cycle()
        raise AssertionError(f"not reached in {limit} cycles")


def make_rig(start_counts: int = 0, **changes: float) -> AxisRig:
    image = ProcessImage()
    for v in declare_drive_variables("d", "x"):
        image.add(v)
    roles = DriveVariables.resolve(image, "d", "x")
    axis = McAxis("x", roles, config(**changes))
    return AxisRig(axis, IdealDrive(roles, counts=start_counts))


def powered_rig(start_counts: int = 0, **changes: float) -> AxisRig:
    rig = make_rig(start_counts, **changes)
    rig.axis.request_power(True)
    rig.until(lambda: rig.axis.state.name == "STANDSTILL", limit=10)
    return rig
