"""A conveyor belt with boxes and two photo eyes, behind the simulated I/O coupler.

The belt moves while the coupler's motor coil is on; a box is put on the belt at the
entry every ``spacing_m`` of belt travel. Each step sets the coupler's discrete inputs
(entry eye, exit eye) and its motor-current register from the belt's state. Stepped
on the PLC's clock (an input hook), so a run on the virtual clock is reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tools.sim.modbus_coupler import SimulatedIoCoupler


@dataclass
class ConveyorPlant:
    """The belt (lengths in m, speeds in m/s).

    Attributes
    ----------
    coupler
        The simulated coupler whose tables the plant drives.
    unit_id
        Unit id of the coupler.
    length_m, speed_m_s, spacing_m, box_m
        Belt length, belt speed, distance between boxes, box length.
    entry_eye_m, exit_eye_m
        Positions of the photo eyes along the belt.
    motor_coil, entry_input, exit_input, current_register
        Addresses in the coupler's tables.
    """

    coupler: SimulatedIoCoupler
    unit_id: int = 1
    length_m: float = 3.0
    speed_m_s: float = 0.5
    spacing_m: float = 0.8
    box_m: float = 0.3
    entry_eye_m: float = 0.2
    exit_eye_m: float = 2.8
    motor_coil: int = 0
    entry_input: int = 0
    exit_input: int = 1
    current_register: int = 0
    boxes: list[float] = field(default_factory=list)
    """Front edge of each box on the belt (m)."""
    delivered: int = 0
    jammed: bool = False
    _last_s: float | None = None
    _since_box_m: float = 1e9

    def jam(self, on: bool = True) -> None:
        """A box sticks at the entry: it stays in the entry eye whatever the belt does."""
        self.jammed = on

    def step(self, now_s: float) -> None:
        """Advance to ``now_s`` and load the coupler's inputs."""
        dt = 0.0 if self._last_s is None else max(0.0, now_s - self._last_s)
        self._last_s = now_s
        unit = self.coupler.units[self.unit_id]
        with self.coupler.lock:
            running = bool(unit.coils[self.motor_coil])
        travel = self.speed_m_s * dt if running else 0.0
        if self._since_box_m >= self.spacing_m and (not self.boxes or
                                                    self.boxes[-1] - self.box_m > 0.0):
            self.boxes.append(0.0)
            self._since_box_m = 0.0
        moved = []
        for k, front in enumerate(self.boxes):
            stuck = self.jammed and k == len(self.boxes) - 1 and front < self.entry_eye_m + \
                self.box_m
            moved.append(front if stuck else front + travel)
        self._since_box_m += travel
        self.boxes = [f for f in moved if f - self.box_m < self.length_m]
        self.delivered += len(moved) - len(self.boxes)
        entry = any(f - self.box_m <= self.entry_eye_m <= f for f in self.boxes)
        exit_ = any(f - self.box_m <= self.exit_eye_m <= f for f in self.boxes)
        if self.jammed and self.boxes:
            entry = True
        with self.coupler.lock:
            unit.discrete[self.entry_input] = entry
            unit.discrete[self.exit_input] = exit_
            # 2.5 A running, 4 A pushing against a stuck box, 0 stopped (0.01 A counts).
            amps = (4.0 if self.jammed else 2.5) if running else 0.0
            unit.input[self.current_register] = round(amps * 100)
