"""Process-image variables a CiA 402 drive exposes, whatever bus carries it.

Every drive ``<drive>`` of device ``<device>`` owns the variables
``<device>.<drive>.<role>`` listed in :class:`DriveRole`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from runtime.address import Area
from runtime.drivers.cia402.state import UNKNOWN_STATE_CODE
from runtime.iec_types import IecType
from runtime.process_image import ProcessImage, Variable


class DriveRole(Enum):
    """Roles of the variables of one CiA 402 drive (the value is the name suffix)."""

    ENABLE = "enable"
    TARGET_POSITION = "target_position"
    POSITION_ACTUAL = "position_actual"
    STATUSWORD = "statusword"
    STATE = "state"
    OPERATION_ENABLED = "operation_enabled"
    FAULT = "fault"
    ERROR_CODE = "error_code"
    FAULT_RESET = "fault_reset"
    HOMING_START = "homing_start"
    HOMING_STATUS = "homing_status"
    CONTROL_BITS = "control_bits"
    PROFILE_VELOCITY = "profile_velocity"
    PROFILE_ACCELERATION = "profile_acceleration"
    PROFILE_DECELERATION = "profile_deceleration"
    PROFILE_READY = "profile_ready"
    TARGET_VELOCITY = "target_velocity"


@dataclass(frozen=True)
class RoleSpec:
    """Area, type, unit and description of one role."""

    area: Area
    iec_type: IecType
    unit: str
    description: str
    writable: bool = False


ROLE_SPECS: dict[DriveRole, RoleSpec] = {
    DriveRole.ENABLE: RoleSpec(
        Area.OUTPUT, IecType.BOOL, "", "request OPERATION_ENABLED", writable=True),
    DriveRole.TARGET_POSITION: RoleSpec(
        Area.OUTPUT, IecType.DINT, "counts", "CSP target position 0x607A"),
    DriveRole.POSITION_ACTUAL: RoleSpec(
        Area.INPUT, IecType.DINT, "counts", "position actual value 0x6064"),
    DriveRole.STATUSWORD: RoleSpec(
        Area.INPUT, IecType.UINT, "", "statusword 0x6041"),
    DriveRole.STATE: RoleSpec(
        Area.INPUT, IecType.INT, "",
        f"CiA 402 state (Cia402State value, {UNKNOWN_STATE_CODE} when undecodable)"),
    DriveRole.OPERATION_ENABLED: RoleSpec(
        Area.INPUT, IecType.BOOL, "", "drive is in OPERATION_ENABLED"),
    DriveRole.FAULT: RoleSpec(
        Area.INPUT, IecType.BOOL, "",
        "drive fault, lost communication or a master-side axis fault"),
    DriveRole.ERROR_CODE: RoleSpec(
        Area.INPUT, IecType.UINT, "", "last EMCY error code / 0x603F (0 = none)"),
    DriveRole.FAULT_RESET: RoleSpec(
        Area.OUTPUT, IecType.BOOL, "",
        "rising edge: acknowledge this drive (fault reset, latched faults cleared)",
        writable=True),
    DriveRole.HOMING_START: RoleSpec(
        Area.OUTPUT, IecType.BOOL, "",
        "TRUE: run the drive's own homing (CiA 402 mode 6); FALSE interrupts it"),
    DriveRole.HOMING_STATUS: RoleSpec(
        Area.INPUT, IecType.USINT, "",
        "drive homing: 0 idle, 1 switching mode, 2 in progress, 3 attained, 4 error"),
    DriveRole.CONTROL_BITS: RoleSpec(
        Area.OUTPUT, IecType.UINT, "",
        "operation mode specific controlword bits 4, 5, 6, 8 (new set-point, change "
        "immediately, relative, halt), added to the Enable operation word"),
    DriveRole.PROFILE_VELOCITY: RoleSpec(
        Area.OUTPUT, IecType.UDINT, "counts/s", "profile velocity 0x6081"),
    DriveRole.PROFILE_ACCELERATION: RoleSpec(
        Area.OUTPUT, IecType.UDINT, "counts/s^2", "profile acceleration 0x6083"),
    DriveRole.PROFILE_DECELERATION: RoleSpec(
        Area.OUTPUT, IecType.UDINT, "counts/s^2", "profile deceleration 0x6084"),
    DriveRole.PROFILE_READY: RoleSpec(
        Area.INPUT, IecType.BOOL, "",
        "the drive holds the profile values (and, in pv, the target velocity)"),
    DriveRole.TARGET_VELOCITY: RoleSpec(
        Area.OUTPUT, IecType.DINT, "counts/s", "profile velocity mode: target velocity "
        "0x60FF"),
}


def drive_variable_name(device: str, drive: str, role: DriveRole) -> str:
    """``<device>.<drive>.<role>``."""
    return f"{device}.{drive}.{role.value}"


def declare_drive_variables(device: str, drive: str) -> list[Variable]:
    """Fresh process-image variables for every role of one drive, in role order."""
    out: list[Variable] = []
    for role, spec in ROLE_SPECS.items():
        initial = UNKNOWN_STATE_CODE if role is DriveRole.STATE else None
        out.append(Variable(
            name=drive_variable_name(device, drive, role),
            area=spec.area,
            iec_type=spec.iec_type,
            value=initial,
            unit=spec.unit,
            writable=spec.writable,
            description=spec.description,
            # The outputs become the drive's controlword and target: not forced
            # without the project's 'force: allowed' (runtime.forcing).
            drive_command=spec.area is Area.OUTPUT,
        ))
    return out


@dataclass
class DriveVariables:
    """The variables of one drive, resolved from a process image."""

    enable: Variable
    target_position: Variable
    position_actual: Variable
    statusword: Variable
    state: Variable
    operation_enabled: Variable
    fault: Variable
    error_code: Variable
    fault_reset: Variable
    homing_start: Variable
    homing_status: Variable
    control_bits: Variable
    profile_velocity: Variable
    profile_acceleration: Variable
    profile_deceleration: Variable
    profile_ready: Variable
    target_velocity: Variable

    @classmethod
    def resolve(cls, image: ProcessImage, device: str, drive: str) -> DriveVariables:
        """Look up every role of ``drive`` in ``image``.

        Raises
        ------
        BindingError
            When a role variable is missing from the image.
        """
        found = {role.value: image[drive_variable_name(device, drive, role)]
                 for role in DriveRole}
        return cls(**found)
