"""The CiA 402 part of a CANopen node: its axis, role variables and what rides its PDOs.

Cycle thread only. The controlword and target go into the RPDO entries that map
0x6040 and 0x607A, the statusword and position are taken from the TPDO entries of
0x6041 and 0x6064; the drive's own homing and a profile mode's objects are written by
SDO on helper threads (:mod:`.drive_homing`, :mod:`.profile_writer`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager

from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.client import SdoClient

from runtime.drivers.canopen.drive_homing import CanopenDriveHoming
from runtime.drivers.canopen.node_mapping import NodeMapping
from runtime.drivers.canopen.pdo_mapping import PdoDirection
from runtime.drivers.canopen.profile_writer import ProfileWriter
from runtime.drivers.canopen.settings import DriveMode
from runtime.drivers.cia402.axis import Cia402Axis
from runtime.drivers.cia402.controlword import Command, controlword
from runtime.drivers.cia402.homing import HomingStatus
from runtime.drivers.cia402.objects import PP_OBJECTS, PV_OBJECTS, Cia402Object
from runtime.drivers.cia402.publish import DriveReading, publish_master_state, publish_reading
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.faults import Severity
from runtime.process_image import Quality

Report = Callable[[str, str, Severity], None]
Transfer = Callable[[], AbstractContextManager[None]]
Slot = tuple[int, int]
"""(PDO number in its direction, entry slot)."""


class DriveLink:
    """One CiA 402 drive on the bus.

    Parameters
    ----------
    name
        Axis name (``<device>.<drive>``).
    variables
        The drive's role variables.
    mode
        Its mode of operation (CSP, PP or PV).
    enable_timeout_cycles
        Cycles one enable step may take.
    """

    def __init__(self, name: str, variables: DriveVariables, mode: DriveMode,
                 enable_timeout_cycles: int) -> None:
        self.variables = variables
        self.mode = mode
        self.sup = DriveSupervision(name, variables, enable_timeout_cycles)
        self.statusword: int | None = None
        """The latched statusword (None: none received yet)."""
        self.position = 0
        """The latched position actual value (counts)."""
        self.homing: CanopenDriveHoming | None = None
        """The drive's own homing (mode 6), when an axis homes by the drive."""
        self.profile: ProfileWriter | None = None
        """0x6081/0x6083/0x6084 kept as the axis asks (a drive in profile position)."""
        if mode is DriveMode.PP:
            self.profile = ProfileWriter(self.label, PP_OBJECTS)
        elif mode is DriveMode.PV:
            self.profile = ProfileWriter(self.label, PV_OBJECTS, positive=2)
        self._cw: Slot = (0, 0)
        self._target: Slot = (0, 0)
        self._sw: Slot = (0, 0)
        self._pos: Slot = (0, 0)

    @property
    def axis(self) -> Cia402Axis:
        return self.sup.axis

    @property
    def label(self) -> str:
        return self.axis.name

    def place(self, mapping: NodeMapping) -> None:
        """Find the role objects in the node's PDO mapping."""
        self._cw = mapping.find(PdoDirection.RPDO, Cia402Object.CONTROLWORD, 0)
        self._target = mapping.find(PdoDirection.RPDO, Cia402Object.TARGET_POSITION, 0)
        self._sw = mapping.find(PdoDirection.TPDO, Cia402Object.STATUSWORD, 0)
        self._pos = mapping.find(PdoDirection.TPDO, Cia402Object.POSITION_ACTUAL, 0)

    def latch(self, tpdo_values: Sequence[list[int | float]], received: Sequence[int]) -> None:
        """Statusword and position from the TPDOs' latched values (``received``: how
        many frames each TPDO has had)."""
        k, slot = self._sw
        self.statusword = int(tpdo_values[k][slot]) & 0xFFFF if received[k] else None
        k, slot = self._pos
        self.position = int(tpdo_values[k][slot])

    def put_outputs(self, rpdo_values: Sequence[list[int | float]], word: int,
                    target: int) -> None:
        """The controlword and target into their RPDO entries."""
        k, slot = self._cw
        rpdo_values[k][slot] = word
        k, slot = self._target
        rpdo_values[k][slot] = target

    def target(self) -> int:
        """The target to send (the actual position until enabled)."""
        return self.sup.target(self.position)

    def step(self, fresh: bool, comm_lost: bool, sdo: SdoClient | None,
             od: ObjectDictionary | None, transfer: Transfer, report: Report) -> int:
        """This cycle's controlword; the profile and homing transfers it needs started.

        ``fresh``: the statusword latched this cycle answers the last SYNC.
        """
        homing = self.homing
        if homing is not None:
            # In homing mode statusword bit 13 is a homing error, not a following error.
            self.axis.csp = not homing.active
        statusword = self.statusword if fresh else None
        word = self.sup.step(statusword, comm_lost=comm_lost)
        for event in self.sup.take_events():
            report(event.kind.value, event.message, event.severity)
        if self.profile is not None:
            self.profile.step(self._profile_asked(), sdo, od, transfer)
        if homing is not None:
            before = homing.status
            bits = homing.step(bool(self.variables.homing_start.value), statusword,
                               self.axis.operation_enabled and not comm_lost,
                               sdo, od, transfer)
            if word == controlword(Command.ENABLE_OPERATION):
                word |= bits
            if homing.status is HomingStatus.ERROR and before is not HomingStatus.ERROR:
                detail = f": {homing.message}" if homing.message else ""
                report("drive_homing_error", f"{self.label}: the drive's homing "
                       f"(method {homing.sequencer.setup.method}) failed{detail}",
                       Severity.WARNING)
        return word

    def join(self, timeout_s: float) -> None:
        """Virtual clock: wait (bounded) for the homing and profile transfers."""
        if self.homing is not None:
            self.homing.join(timeout_s)
        if self.profile is not None:
            self.profile.join(timeout_s)

    def publish(self, reading: DriveReading, now_s: float) -> None:
        """The reading and the master's state into the role variables."""
        v = self.variables
        if not self.axis.operation_enabled or reading.comm_lost:
            # Follow-up: while the drive is not enabled the target output tracks the
            # actual position, so enabling never makes the drive jump to a stale target.
            v.target_position.set(self.position, Quality.GOOD, now_s)
        publish_reading(v, self.sup, reading, now_s)
        status = self.homing.status if self.homing is not None else HomingStatus.IDLE
        ready = self.profile is not None and self.profile.ready(self._profile_asked())
        publish_master_state(v, status, ready, now_s)

    def _profile_asked(self) -> tuple[int, int, int]:
        """What the axis asks of its drive's profile objects, counts: (0x6081, 0x6083,
        0x6084) in profile position, (0x6083, 0x6084, 0x60FF) in profile velocity."""
        v = self.variables
        ramps = (int(v.profile_acceleration.value or 0),
                 int(v.profile_deceleration.value or 0))
        if self.mode is DriveMode.PV:
            return (*ramps, int(v.target_velocity.value or 0))
        return (int(v.profile_velocity.value or 0), *ramps)
