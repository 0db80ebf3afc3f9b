"""Host side of the Tc2_System items of the ST platform library (io_config/platform/tc2).

Each function here is the body of an ST ``FUNCTION`` declared in the platform library
with ``{attribute 'python' := 'function_blocks.st_runtime.tc2_system:NAME'}``; the
compiler calls it as ``f(ctx, *inputs)`` with the task's :class:`CycleContext`.
Semantics follow Beckhoff Infosys, Tc2_System (pages cited per function).
"""

from __future__ import annotations

from function_blocks.st_runtime import platform_log
from runtime.function_block import CycleContext

#: ADSLOGSTR's message limit: "The length of the message is limited to 253 bytes"
#: (Infosys, Tc2_System, ADSLOGSTR).
ADSLOG_MAX_CHARS = 253
_TICKS_PER_S = 10_000_000  # 100 ns units (GETCPUCOUNTER, PlcTaskSystemInfo.CycleTime)


def adslogstr(ctx: CycleContext, msg_ctrl_mask: int, msg_fmt_str: str, str_arg: str) -> int:
    """``ADSLOGSTR(msgCtrlMask, msgFmtStr, strArg) : DINT``: the format string with
    ``%s`` replaced by ``strArg``, cut to 253 characters, to the run's log.

    Infosys, Tc2_System, ADSLOGSTR (https://infosys.beckhoff.com/content/1033/
    tcplclib_tc2_system/31033611.html). Only the first ``%s`` is replaced, as the
    function takes one argument. Returns 0 (no error).
    """
    text = msg_fmt_str.replace("%s", str_arg, 1)[:ADSLOG_MAX_CHARS]
    platform_log.emit(int(msg_ctrl_mask), text)
    return 0


def adslogdint(ctx: CycleContext, msg_ctrl_mask: int, msg_fmt_str: str, dint_arg: int) -> int:
    """``ADSLOGDINT(msgCtrlMask, msgFmtStr, dintArg) : DINT``: the format string with
    ``%d`` replaced by the decimal ``dintArg``, cut to 253 characters, to the run's log.

    Infosys, Tc2_System, ADSLOGDINT (https://infosys.beckhoff.com/content/1033/
    tcplclib_tc2_system/31030539.html). Returns 0 (no error).
    """
    text = msg_fmt_str.replace("%d", str(int(dint_arg)), 1)[:ADSLOG_MAX_CHARS]
    platform_log.emit(int(msg_ctrl_mask), text)
    return 0


def cpu_counter(ctx: CycleContext) -> int:
    """The count behind ``GETCPUCOUNTER``: the task clock at the start of this cycle in
    100 ns ticks (an LWORD).

    Infosys, Tc2_System, GETCPUCOUNTER (https://infosys.beckhoff.com/content/1033/
    tcplclib_tc2_system/30963979.html): a relative 64-bit count in 100 ns units. On the
    virtual clock this is the PLC time, so that runs repeat exactly; the count does not
    advance within one cycle.
    """
    return round(ctx.now_s * _TICKS_PER_S) & 0xFFFF_FFFF_FFFF_FFFF


def task_cycle_time(ctx: CycleContext) -> int:
    """``PlcTaskSystemInfo.CycleTime``: the task interval in 100 ns (a UDINT).

    Infosys, TC3 PLC, PlcTaskSystemInfo (https://infosys.beckhoff.com/content/1033/
    tc3_plc_intro/714821259.html).
    """
    return round(ctx.dt_s * _TICKS_PER_S) & 0xFFFF_FFFF


def task_cycle_count(ctx: CycleContext) -> int:
    """``PlcTaskSystemInfo.CycleCount``: this cycle's number, counted from 0 (a UDINT)."""
    return ctx.cycle & 0xFFFF_FFFF


def task_first_cycle(ctx: CycleContext) -> bool:
    """``PlcTaskSystemInfo.FirstCycle``: TRUE in the task's first cycle."""
    return ctx.cycle == 0
