"""Test rig of the canopen/cia402 tests: master + simulated drives on a private channel.

Everything opened here is closed by the context manager; the autouse fixtures of
conftest.py fail a test that leaks a thread or a virtual bus.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import can

from runtime.drivers.canopen.master import CanopenMaster
from runtime.faults import Fault
from runtime.process_image import ProcessImage, Variable
from tools.sim.canopen_drive import DEFAULT_EDS, SimulatedCanopenDrives

PERIOD_S = 0.01
AWAIT_S = 0.5


def unique_channel(prefix: str = "t") -> str:
    return f"{prefix}-{uuid.uuid4().hex[:10]}"


SDO_TIMEOUT_MS = 3000
"""The rig's SDO timeout (the master's default is 300 ms): the simulated drive answers
from a thread of the test's process, which a loaded CI machine may not run for longer
than 0.3 s. A test of a silent node gives its own."""


def settings_for(channel: str, n_drives: int = 4, **master: Any) -> dict[str, Any]:
    drive_extra = master.pop("drive_extra", {})
    master.setdefault("sdo_timeout_ms", SDO_TIMEOUT_MS)
    return {
        "interface": "virtual",
        "channel": channel,
        **master,
        "drives": {f"winch{n}": {"node_id": n, "eds": str(DEFAULT_EDS), **drive_extra}
                   for n in range(1, n_drives + 1)},
    }


class Capture:
    """A listening bus: frames are drained on demand, no thread."""

    def __init__(self, channel: str) -> None:
        self.bus = can.Bus(interface="virtual", channel=channel)

    def frames(self) -> list[tuple[int, bytes]]:
        out = []
        while True:
            msg = self.bus.recv(0.0)
            if msg is None:
                return out
            out.append((msg.arbitration_id, bytes(msg.data)))

    def close(self) -> None:
        self.bus.shutdown()


@dataclass
class Rig:
    master: CanopenMaster
    sim: SimulatedCanopenDrives
    image: ProcessImage
    faults: list[Fault]
    now_s: float = 0.0
    cycles: int = 0
    codes: list[str] = field(default_factory=list)

    def var(self, drive: int, role: str) -> Variable:
        return self.image[f"drives.winch{drive}.{role}"]

    def enable(self, on: bool = True) -> None:
        for n in self.sim.node_ids:
            self.var(n, "enable").set(on)

    def cycle(self, n: int = 1, await_s: float = AWAIT_S) -> None:
        """n PLC cycles on the virtual clock: await, read, (blocks), write."""
        for _ in range(n):
            self.master.await_inputs(await_s)
            self.master.read_inputs(self.now_s)
            self.master.write_outputs(self.now_s)
            self.now_s += PERIOD_S
            self.cycles += 1

    def states(self) -> list[int]:
        return [int(self.var(n, "state").value) for n in self.sim.node_ids]

    def fault_codes(self) -> list[str]:
        return [f.code for f in self.faults]


@contextmanager
def rig(n_drives: int = 4, open_master: bool = True, capture: bool = False,
        positions: list[float] | None = None, sim_options: dict[str, Any] | None = None,
        **master: Any) -> Iterator[tuple[Rig, Capture | None]]:
    channel = unique_channel()
    settings = settings_for(channel, n_drives, **master)
    image = ProcessImage()
    for v in CanopenMaster.declare_variables("drives", settings):
        image.add(v)
    faults: list[Fault] = []
    cap = Capture(channel) if capture else None
    sim = SimulatedCanopenDrives.from_settings(settings, initial_positions_counts=positions,
                                               **(sim_options or {}))
    drv = CanopenMaster("drives", settings, image, faults.append)
    try:
        sim.start()
        if open_master:
            drv.open()
        yield Rig(drv, sim, image, faults), cap
    finally:
        drv.close()
        sim.stop()
        if cap is not None:
            cap.close()
