"""PLCopen Motion Control Part 1 function blocks, acting on the project's ``axes:``.

``MOTION_BLOCKS`` maps the PLCopen names to the classes so that a project can say
``type: MC_MoveAbsolute``.
"""

from __future__ import annotations

from function_blocks.motion.administrative import MC_Home, MC_Power, MC_Reset, MC_SetPosition
from function_blocks.motion.move_velocity import MC_MoveVelocity
from function_blocks.motion.moves import MC_MoveAbsolute, MC_MoveAdditive, MC_MoveRelative
from function_blocks.motion.parameters import MC_ReadParameter, MC_WriteParameter
from function_blocks.motion.read_blocks import (
    MC_ReadActualPosition,
    MC_ReadActualVelocity,
    MC_ReadAxisError,
    MC_ReadStatus,
)
from function_blocks.motion.stops import MC_Halt, MC_Stop
from runtime.function_block import FunctionBlock

MOTION_BLOCKS: dict[str, type[FunctionBlock]] = {
    cls.__name__: cls
    for cls in (
        MC_Power, MC_Reset, MC_Home, MC_SetPosition,
        MC_MoveAbsolute, MC_MoveRelative, MC_MoveAdditive, MC_MoveVelocity,
        MC_Stop, MC_Halt,
        MC_ReadStatus, MC_ReadActualPosition, MC_ReadActualVelocity, MC_ReadAxisError,
        MC_ReadParameter, MC_WriteParameter,
    )
}

__all__ = [
    "MOTION_BLOCKS",
    "MC_Halt",
    "MC_Home",
    "MC_MoveAbsolute",
    "MC_MoveAdditive",
    "MC_MoveRelative",
    "MC_MoveVelocity",
    "MC_Power",
    "MC_ReadActualPosition",
    "MC_ReadActualVelocity",
    "MC_ReadAxisError",
    "MC_ReadParameter",
    "MC_ReadStatus",
    "MC_Reset",
    "MC_SetPosition",
    "MC_Stop",
    "MC_WriteParameter",
]
