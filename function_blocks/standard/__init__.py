"""IEC 61131-3 standard function blocks: timers, edge triggers, counters, bistables.

``STANDARD_BLOCKS`` maps the standard names to the classes so that a project can say
``type: TON``.
"""

from __future__ import annotations

from function_blocks.standard.bistables import RS, SR
from function_blocks.standard.counters import (
    CTD,
    CTD_DINT,
    CTD_LINT,
    CTD_UDINT,
    CTD_ULINT,
    CTU,
    CTU_DINT,
    CTU_LINT,
    CTU_UDINT,
    CTU_ULINT,
    CTUD,
    CTUD_DINT,
    CTUD_LINT,
    CTUD_UDINT,
    CTUD_ULINT,
)
from function_blocks.standard.timers import TOF, TON, TP
from function_blocks.standard.triggers import F_TRIG, R_TRIG
from runtime.function_block import FunctionBlock

STANDARD_BLOCKS: dict[str, type[FunctionBlock]] = {
    cls.__name__: cls
    for cls in (
        TON, TOF, TP,
        R_TRIG, F_TRIG,
        CTU, CTD, CTUD,
        CTU_DINT, CTU_LINT, CTU_UDINT, CTU_ULINT,
        CTD_DINT, CTD_LINT, CTD_UDINT, CTD_ULINT,
        CTUD_DINT, CTUD_LINT, CTUD_UDINT, CTUD_ULINT,
        SR, RS,
    )
}

__all__ = [
    "CTD", "CTD_DINT", "CTD_LINT", "CTD_UDINT", "CTD_ULINT",
    "CTU", "CTUD", "CTUD_DINT", "CTUD_LINT", "CTUD_UDINT", "CTUD_ULINT",
    "CTU_DINT", "CTU_LINT", "CTU_UDINT", "CTU_ULINT",
    "F_TRIG", "RS", "R_TRIG", "SR", "STANDARD_BLOCKS", "TOF", "TON", "TP",
]
