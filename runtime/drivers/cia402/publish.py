"""How a CiA 402 drive's inputs reach its role variables, the same on every bus.

The bus layer says what it latched (:class:`DriveReading`) or that nothing came
(:func:`publish_missed`); the rules are here once:

- statusword, position actual, state and ``operation_enabled`` carry the reading's
  quality; ``operation_enabled`` is False while communication is lost;
- ``fault`` is the drive's Fault (or fault reaction), lost communication or a
  master-side axis fault (:class:`~runtime.drivers.cia402.supervision.DriveSupervision`);
  with a reading, it and ``error_code`` are GOOD (what the master latched, even the
  last values of a lost drive, is known);
- a bus that had no reading this cycle (Modbus: no answer) keeps the last values with
  the link's quality; a link that is BAD shows the drive not enabled and faulted;
- ``homing_status`` and ``profile_ready`` are the master's own state, GOOD every cycle
  (:func:`publish_master_state`).
"""

from __future__ import annotations

from dataclasses import dataclass

from runtime.drivers.cia402.homing import HomingStatus
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State, decode_state, state_code
from runtime.drivers.cia402.supervision import DriveSupervision
from runtime.process_image import Quality

FAULT_STATES = (Cia402State.FAULT, Cia402State.FAULT_REACTION_ACTIVE)


@dataclass(frozen=True)
class DriveReading:
    """What the bus layer latched of one drive this cycle.

    Attributes
    ----------
    statusword
        0x6041 (UINT16); None when the drive never sent one (state unknown).
    position
        Position actual value 0x6064 (counts).
    error_code
        The drive's error code (EMCY or 0x603F; 0 = none).
    quality
        Quality of the statusword, position, state and ``operation_enabled``.
    comm_lost
        Communication with the drive is lost (the reading is the last one kept).
    """

    statusword: int | None
    position: int
    error_code: int
    quality: Quality = Quality.GOOD
    comm_lost: bool = False


def publish_reading(v: DriveVariables, sup: DriveSupervision, reading: DriveReading,
                    now_s: float) -> None:
    """The latched inputs into the drive's role variables (see the module docstring)."""
    quality = reading.quality
    state = decode_state(reading.statusword) if reading.statusword is not None else None
    v.position_actual.set(reading.position, quality, now_s)
    v.statusword.set(reading.statusword or 0, quality, now_s)
    v.state.set(state_code(state), quality, now_s)
    v.operation_enabled.set(state is Cia402State.OPERATION_ENABLED and not reading.comm_lost,
                            quality, now_s)
    v.fault.set(bool(state in FAULT_STATES or reading.comm_lost or sup.axis_fault),
                Quality.GOOD, now_s)
    v.error_code.set(reading.error_code, Quality.GOOD, now_s)


def publish_missed(v: DriveVariables, quality: Quality, now_s: float) -> None:
    """No reading this cycle: the last values stay, with the link's ``quality``."""
    for var in (v.statusword, v.position_actual, v.state, v.error_code):
        var.quality = quality
    if quality is Quality.BAD:
        v.operation_enabled.set(False, Quality.BAD, now_s)
        v.fault.set(True, Quality.BAD, now_s)
    else:
        v.operation_enabled.quality = quality
        v.fault.quality = quality


def publish_master_state(v: DriveVariables, homing: HomingStatus, profile_ready: bool,
                         now_s: float) -> None:
    """The master's own state of the drive: its homing sequencer and profile writes."""
    v.homing_status.set(int(homing), Quality.GOOD, now_s)
    v.profile_ready.set(profile_ready, Quality.GOOD, now_s)
