"""What the CANopen master keeps about one node, split by the thread that writes it.

- :class:`NodeInbox`: written by the receive thread (EMCY, whether an SDO transfer is
  under way) and the late-configuration thread (``ready``), under the receiver's lock;
  the cycle takes it whole once per cycle (:meth:`NodeInbox.take`).
- :class:`ReceivedPdo`: one TPDO, its frame written by the receive thread (under the
  same lock), its latched values by the cycle.
- :class:`NodeLink`: the rest, cycle thread only (supervision flags, the CiA 402 part
  :class:`~runtime.drivers.canopen.drive_link.DriveLink` when the node is a drive).
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.client import SdoClient

from runtime.drivers.canopen.drive_link import DriveLink
from runtime.drivers.canopen.emcy import EmcyMessage, EmcyRecord
from runtime.drivers.canopen.malformed_frames import MalformedFrames
from runtime.drivers.canopen.node_mapping import PdoPlan
from runtime.drivers.canopen.node_state import NodeState
from runtime.drivers.canopen.sdo_configuration import DrivePlan
from runtime.drivers.canopen.settings import DriveSettings
from runtime.process_image import ProcessImage, Variable

EMCY_QUEUE = 64
"""EMCY frames kept between two cycles: a babbling node must not eat memory."""
EMCY_HISTORY = 16
"""EMCY frames kept per node for the status (newest last)."""

EntryBindings = list[tuple[int, Variable, int | None]]
"""(entry slot, variable, bit or None for the whole entry) of one PDO."""


@dataclass
class ReceivedPdo:
    """One TPDO as the master receives it."""

    plan: PdoPlan
    variables: EntryBindings
    # Written by the receive thread (under the receiver's lock).
    rx_count: int = 0
    rx_data: bytes = b""
    # Cycle-thread state.
    owed_base: int = 0
    last_read: int = 0
    values: list[int | float] = field(default_factory=list)
    fresh: bool = False

    @property
    def cob_id(self) -> int:
        return self.plan.layout.cob_id


@dataclass
class SentPdo:
    """One RPDO as the master sends it (cycle thread only)."""

    plan: PdoPlan
    variables: EntryBindings
    values: list[int | float]

    def take_outputs(self) -> None:
        """The entries from their variables (a BOOL sets or clears its bit)."""
        for slot, var, bit in self.variables:
            if bit is None:
                self.values[slot] = var.value
            elif var.value:
                self.values[slot] = int(self.values[slot]) | (1 << bit)
            else:
                self.values[slot] = int(self.values[slot]) & ~(1 << bit)


@dataclass
class NodeInbox:
    """What other threads hand the cycle, under the receiver's lock."""

    emcy: list[EmcyMessage] = field(default_factory=list)
    """EMCY frames since the last cycle (at most :data:`EMCY_QUEUE`)."""
    sdo_active: bool = False
    """An SDO transfer is under way: its responses are taken, others dropped."""
    ready: NodeState | None = None
    """The late configuration's outcome, until the cycle takes it."""

    def add_emcy(self, msg: EmcyMessage) -> None:
        """Queue one EMCY (dropped beyond :data:`EMCY_QUEUE`)."""
        if len(self.emcy) < EMCY_QUEUE:
            self.emcy.append(msg)

    def take(self) -> tuple[list[EmcyMessage], NodeState | None]:
        """The EMCYs and the late configuration's outcome, emptied."""
        out = (self.emcy, self.ready)
        self.emcy = []
        self.ready = None
        return out


@dataclass
class NodeLink:
    """One node: its settings, object dictionary, PDOs and supervision state."""

    settings: DriveSettings
    drive: DriveLink | None
    """The CiA 402 part (None: any other node)."""
    od: ObjectDictionary | None = None
    plan: DrivePlan | None = None
    sdo: SdoClient | None = None
    tpdos: list[ReceivedPdo] = field(default_factory=list)
    rpdos: list[SentPdo] = field(default_factory=list)
    state: NodeState = NodeState.WAITING
    inbox: NodeInbox = field(default_factory=NodeInbox)
    sdo_lock: threading.Lock = field(default_factory=threading.Lock)
    """One SDO transfer at a time on the node (boot, program, homing, profile)."""
    malformed: MalformedFrames = field(default_factory=MalformedFrames)
    # Cycle-thread state.
    missed: int = 0
    pdo_lost: bool = False
    hb_lost: bool = False
    pdo_reported: bool = False
    hb_reported: bool = False
    error_code: int = 0
    clear_error_on_recovery: bool = False
    """Clear ``error_code`` once the drive is out of Fault (set by an acknowledge)."""
    emcy_history: deque[EmcyRecord] = field(
        default_factory=lambda: deque(maxlen=EMCY_HISTORY))

    @property
    def comm_lost(self) -> bool:
        return self.pdo_lost or self.hb_lost or not self.state.active

    @property
    def node_id(self) -> int:
        return self.settings.node_id

    @property
    def label(self) -> str:
        return self.drive.label if self.drive is not None else self.settings.name

    @property
    def counts(self) -> bool:
        """Part of the device's quality and re-arm decisions (optional nodes that are
        absent are not)."""
        return self.settings.mandatory or self.state.active

    def bind_pdos(self, image: ProcessImage) -> None:
        """The PDOs of the node's plan bound to their variables; an RPDO entry starts
        at its EDS default."""
        assert self.od is not None and self.plan is not None
        mapping = self.plan.mapping
        self.tpdos = [ReceivedPdo(p, _slots(p, image), values=[0] * len(p.layout.entries))
                      for p in mapping.tpdos]
        self.rpdos = []
        for p in mapping.rpdos:
            values: list[int | float] = []
            for e in p.layout.entries:
                var = self.od.get_variable(e.index, e.subindex)
                default = var.default if var is not None else 0
                values.append(default if isinstance(default, (int, float)) else 0)
            self.rpdos.append(SentPdo(p, _slots(p, image), values))
        if self.drive is not None:
            self.drive.place(mapping)

    def status(self) -> dict[str, Any]:
        """The node's entry in the master's status."""
        entry: dict[str, Any] = {
            "node_id": self.node_id,
            "profile": self.settings.profile.name.lower(),
            "node_state": self.state.value,
            "heartbeat_lost": self.hb_lost,
            "pdo_lost": self.pdo_lost,
            "malformed_frames": self.malformed.as_dict(),
            "emcy_history": [r.as_dict() for r in self.emcy_history],
        }
        if self.drive is not None:
            state = self.drive.axis.state
            entry.update({
                "state": state.name if state is not None else "UNKNOWN",
                "statusword": self.drive.statusword,
                "position_actual": self.drive.position,
                "error_code": self.error_code,
            })
        return entry

    def rearm(self) -> None:
        """Operator acknowledge: conditions still present are reported again."""
        self.pdo_reported = False
        self.hb_reported = False
        self.clear_error_on_recovery = True
        self.malformed.warned = False  # frames after the acknowledge warn again


def _slots(plan: PdoPlan, image: ProcessImage) -> EntryBindings:
    return [(b.slot, image[b.variable.name], b.bit) for b in plan.bindings]
