"""The CiA 402 objects a simulated drive's model holds: read live, written into the
model, and the limit objects it reloads after a write (SDO or PDO)."""

from __future__ import annotations

from collections.abc import Callable

from runtime.drivers.cia402.objects import (
    HOMING_SPEED_SWITCH_SUB,
    HOMING_SPEED_ZERO_SUB,
    Cia402Object,
)
from tools.sim.drive_model import Cia402DriveModel

Obj = Cia402Object
ERROR_REGISTER = 0x1001
"""CiA 301 error register (UINT8)."""
LIMIT_OBJECTS = frozenset({
    Obj.FOLLOWING_ERROR_WINDOW, Obj.FOLLOWING_ERROR_TIMEOUT, Obj.PROFILE_VELOCITY,
    Obj.PROFILE_ACCELERATION, Obj.QUICK_STOP_DECELERATION, Obj.QUICK_STOP_OPTION,
    Obj.SOFTWARE_POSITION_LIMIT, Obj.HOME_OFFSET, Obj.HOMING_METHOD, Obj.HOMING_SPEEDS,
    Obj.HOMING_ACCELERATION, Obj.PROFILE_DECELERATION, Obj.MAX_PROFILE_VELOCITY})
"""Objects the model takes its limits, profile and homing parameters from."""

Stored = Callable[[int, int, float], float]
"""(index, subindex, value if the EDS lacks it) -> the stored value."""


class DriveObjects:
    """The objects of one drive model.

    Parameters
    ----------
    model
        The drive's model (its state machine, profile and homing).
    """

    def __init__(self, model: Cia402DriveModel) -> None:
        self.model = model
        m = model
        self._live: dict[tuple[int, int], Callable[[], int]] = {
            (Obj.STATUSWORD, 0): m.statusword,
            (Obj.POSITION_ACTUAL, 0): lambda: m.position_actual_counts,
            (Obj.VELOCITY_ACTUAL, 0): lambda: m.velocity_actual_counts_s,
            (Obj.TORQUE_ACTUAL, 0): lambda: m.torque_actual_permille,
            (Obj.MODES_OF_OPERATION_DISPLAY, 0): lambda: m.mode_display,
            (Obj.POSITION_DEMAND, 0): lambda: round(m.demand_counts),
            (Obj.FOLLOWING_ERROR_ACTUAL, 0): lambda: round(m.following_error_counts),
            (Obj.ERROR_CODE, 0): lambda: m.error_code,
            (ERROR_REGISTER, 0): lambda: m.error_register,
            (Obj.CONTROLWORD, 0): lambda: m.controlword,
            (Obj.TARGET_POSITION, 0): lambda: m.target_counts,
            (Obj.MODES_OF_OPERATION, 0): lambda: m.mode_requested,
            (Obj.TARGET_VELOCITY, 0): lambda: round(m.pv.target_velocity),
        }

    def live(self, index: int, subindex: int) -> int | None:
        """The value the model holds now (None: an object it does not hold)."""
        getter = self._live.get((index, subindex))
        return None if getter is None else getter()

    def write(self, index: int, value: int) -> bool:
        """Into the model: controlword, target position, mode, target velocity; False
        for any other object (the SDO server stores it)."""
        m = self.model
        if index == Obj.CONTROLWORD:
            m.apply_controlword(value)
        elif index == Obj.TARGET_POSITION:
            m.set_target(value)
        elif index == Obj.MODES_OF_OPERATION:
            m.set_mode(value)
        elif index == Obj.TARGET_VELOCITY:
            m.set_target_velocity(value)
        else:
            return False
        return True

    def reload_limits(self, get: Stored) -> None:
        """The limits, profile and homing parameters from the stored objects."""
        lim = self.model.limits
        lim.following_error_window_counts = get(Obj.FOLLOWING_ERROR_WINDOW, 0,
                                                lim.following_error_window_counts)
        lim.following_error_timeout_s = get(Obj.FOLLOWING_ERROR_TIMEOUT, 0,
                                            lim.following_error_timeout_s * 1000) / 1000
        lim.max_velocity_counts_s = get(Obj.PROFILE_VELOCITY, 0, lim.max_velocity_counts_s)
        lim.max_acceleration_counts_s2 = get(Obj.PROFILE_ACCELERATION, 0,
                                             lim.max_acceleration_counts_s2)
        lim.quick_stop_deceleration_counts_s2 = get(Obj.QUICK_STOP_DECELERATION, 0,
                                                    lim.quick_stop_deceleration_counts_s2)
        lim.quick_stop_option = int(get(Obj.QUICK_STOP_OPTION, 0, lim.quick_stop_option))
        lim.min_position_counts = int(get(Obj.SOFTWARE_POSITION_LIMIT, 1,
                                          lim.min_position_counts))
        lim.max_position_counts = int(get(Obj.SOFTWARE_POSITION_LIMIT, 2,
                                          lim.max_position_counts))
        pp = self.model.profile
        pp.profile_velocity_counts_s = get(Obj.PROFILE_VELOCITY, 0, pp.profile_velocity_counts_s)
        pp.max_profile_velocity_counts_s = get(Obj.MAX_PROFILE_VELOCITY, 0,
                                               pp.max_profile_velocity_counts_s)
        pp.acceleration_counts_s2 = get(Obj.PROFILE_ACCELERATION, 0, pp.acceleration_counts_s2)
        pp.deceleration_counts_s2 = get(Obj.PROFILE_DECELERATION, 0, pp.deceleration_counts_s2)
        hp = self.model.homing.parameters
        hp.method = int(get(Obj.HOMING_METHOD, 0, hp.method))
        hp.switch_speed_counts_s = get(Obj.HOMING_SPEEDS, HOMING_SPEED_SWITCH_SUB,
                                       hp.switch_speed_counts_s)
        hp.zero_speed_counts_s = get(Obj.HOMING_SPEEDS, HOMING_SPEED_ZERO_SUB,
                                     hp.zero_speed_counts_s)
        hp.acceleration_counts_s2 = get(Obj.HOMING_ACCELERATION, 0, hp.acceleration_counts_s2)
        hp.home_offset_counts = int(get(Obj.HOME_OFFSET, 0, hp.home_offset_counts))
