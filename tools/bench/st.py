"""Benchmark of blocks compiled from Structured Text: cost per call of the ST tracking
controller (io_config/st_logic/tracking_controller.st) beside the Python one
(function_blocks/tracking/controller.py), same inputs, same run, interleaved; and the
cost of a METHOD call beside the call of an FB instance doing the same work."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from function_blocks.tracking.controller import TrackingController
from io_config.structured_text.st_library import compile_text, load_library
from runtime.function_block import CycleContext, FunctionBlock
from runtime.stats import summarize

ST_FILE = Path(__file__).resolve().parents[2] / "io_config" / "st_logic" / \
    "tracking_controller.st"
PARAMS = {"deadband_mm": 3.0, "hysteresis_mm": 1.5, "lead_time_s": 0.03,
          "sensor_latency_cycles": 1}


def _inputs(k: int) -> dict[str, Any]:
    """A magnet on a 20 mm circle at 0.5 Hz seen from an EE that lags it, 10 ms cycles."""
    t = k * 0.01
    mx, my = 20.0 * math.cos(math.pi * t), 20.0 * math.sin(math.pi * t)
    ex, ey = 20.0 * math.cos(math.pi * (t - 0.1)), 20.0 * math.sin(math.pi * (t - 0.1))
    return {"offset_x_mm": mx - ex, "offset_y_mm": my - ey, "offset_z_mm": 60.0,
            "estimate_ok": k % 97 != 0, "ee_x_mm": ex, "ee_y_mm": ey, "enable": True,
            "filtered_valid": False}


def _drive(block: FunctionBlock, inputs: list[dict[str, Any]], ctxs: list[CycleContext]
           ) -> float:
    d = block.__dict__
    t0 = time.perf_counter()
    for values, ctx in zip(inputs, ctxs, strict=True):
        d.update(values)
        block.call(ctx)
    return (time.perf_counter() - t0) / len(inputs)


def bench_st_tracker(calls: int = 2000, rounds: int = 15) -> dict[str, Any]:
    """Per-call cost (us) of both trackers and the largest difference of their targets.

    Returns
    -------
    dict
        ``python_us`` and ``st_us`` (median and p99 over ``rounds`` rounds of ``calls``
        calls, each call's input update included), ``ratio_p50`` (ST / Python) and
        ``max_target_diff_mm`` over the first round.
    """
    st_cls = load_library([ST_FILE]).block("TrackingController")
    inputs = [_inputs(k) for k in range(calls)]
    ctxs = [CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k) for k in range(calls)]
    py_block = TrackingController("py", PARAMS)
    st_block = st_cls("st", PARAMS)
    diff = 0.0
    for values, ctx in zip(inputs, ctxs, strict=True):
        for b in (py_block, st_block):
            b.__dict__.update(values)
            b.call(ctx)
        diff = max(diff, abs(py_block.target_x_mm - st_block.__dict__["target_x_mm"]),
                   abs(py_block.target_y_mm - st_block.__dict__["target_y_mm"]))
    py_us: list[float] = []
    st_us: list[float] = []
    for _ in range(rounds):
        py_block.reset()
        st_block.reset()
        py_us.append(_drive(py_block, inputs, ctxs) * 1e6)
        st_us.append(_drive(st_block, inputs, ctxs) * 1e6)
    py_s, st_s = summarize(py_us), summarize(st_us)
    return {"calls_per_round": calls, "rounds": rounds, "python_us": py_s, "st_us": st_s,
            "ratio_p50": round(st_s["p50"] / py_s["p50"], 3),
            "max_target_diff_mm": diff}


#: The same work as a METHOD and as the body of an FB called with an input and an
#: output: each driver makes ``CALLS_PER_CYCLE`` calls per cycle.
METHOD_BENCH_ST = """\
FUNCTION_BLOCK FB_Acc
VAR_INPUT x : DINT; END_VAR
VAR_OUTPUT y : DINT; END_VAR
VAR acc : DINT; END_VAR
acc := acc + x;
y := acc;
END_FUNCTION_BLOCK

METHOD Add : DINT
VAR_INPUT v : DINT; END_VAR
acc := acc + v;
Add := acc;
END_METHOD

FUNCTION_BLOCK FB_ByMethod
VAR_OUTPUT r : DINT; END_VAR
VAR a : FB_Acc; i : INT; END_VAR
FOR i := 1 TO 50 DO
  r := a.Add(i);
END_FOR
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_ByCall
VAR_OUTPUT r : DINT; END_VAR
VAR a : FB_Acc; i : INT; END_VAR
FOR i := 1 TO 50 DO
  a(x := i, y => r);
END_FOR
END_FUNCTION_BLOCK
"""
CALLS_PER_CYCLE = 50


def _cycles(block: FunctionBlock, ctxs: list[CycleContext]) -> float:
    t0 = time.perf_counter()
    for ctx in ctxs:
        block.call(ctx)
    return (time.perf_counter() - t0) / (len(ctxs) * CALLS_PER_CYCLE)


def bench_st_method_call(cycles: int = 400, rounds: int = 15) -> dict[str, Any]:
    """Cost (us) of ``r := a.Add(i)`` (a METHOD) beside ``a(x := i, y => r)`` (an FB
    call), each in a loop of the generated code, rounds interleaved.

    Returns
    -------
    dict
        ``method_us`` and ``fb_call_us`` (median and p99 per call over ``rounds``
        rounds), ``ratio_p50`` (method / FB call, the issue's target: <= 1.3) and
        ``same_result`` (both drivers computed the same sums).
    """
    lib = compile_text(METHOD_BENCH_ST, "<bench_method>.st")
    by_method = lib.block("FB_ByMethod")("m")
    by_call = lib.block("FB_ByCall")("c")
    ctxs = [CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k) for k in range(cycles)]
    method_us: list[float] = []
    call_us: list[float] = []
    for _ in range(rounds):
        method_us.append(_cycles(by_method, ctxs) * 1e6)
        call_us.append(_cycles(by_call, ctxs) * 1e6)
    m_s, c_s = summarize(method_us), summarize(call_us)
    return {"calls_per_round": cycles * CALLS_PER_CYCLE, "rounds": rounds,
            "method_us": m_s, "fb_call_us": c_s,
            "ratio_p50": round(m_s["p50"] / c_s["p50"], 3),
            "same_result": by_method.__dict__["r"] == by_call.__dict__["r"]}
